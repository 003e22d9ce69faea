"""The thesis's offline design calculators: sizing, stability, magnetorquer, coil driver,
magnetometer, field maps, torsion pendulum, sensor accuracy (``adcskit design``). Gain
synthesis is ``adcskit.synthesis``, the analyses that run simulations ``adcskit.analysis``."""
