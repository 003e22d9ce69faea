"""Analysis tools that run simulations or build the loop's parts: the closed loop's monodromy
(``closed_loop``) and the steady-state knowledge budget of an estimator (``knowledge``). Above
``adcskit.simulate``."""
