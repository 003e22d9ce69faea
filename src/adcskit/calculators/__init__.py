"""The thesis's offline design calculators: sizing, stability, magnetorquer, coil driver,
magnetometer, field maps, torsion pendulum, sensor accuracy; no loop runs here. The commands
are ``adcskit design ...`` and, from Python, ``adcskit.design``; gain synthesis is
``adcskit.synthesis``, the analyses that run simulations ``adcskit.analysis``."""
