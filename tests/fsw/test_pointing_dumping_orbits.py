"""Torquer-only momentum dumping over many orbits: the wheels' momentum stays bounded."""

import numpy as np

from adcskit.simulate import execute, prepare


def test_dumping_keeps_the_wheel_momentum_bounded_over_five_orbits(wheel_sat):
    # A 3U nadir pointing for five orbits under a residual dipole D = 0.01 A m^2 along z_b,
    # the coils (0.2 A m^2) dumping towards h_t = 0 with k = 0.01 /s. The disturbance D x B
    # is perpendicular to B, i.e. always in the part of the excess e = h_w - h_t that the
    # coils remove (m x B = -k e_perp), and with the field's direction turning in the orbit
    # plane <|e_perp|^2> >= |e|^2 / 2, so d|e|^2/dt <= 2 |e| |D| B_max - k |e|^2 on average:
    # |e| settles below 2 |D| B_max / k = 9.4e-5 N m s (B_max = 4.7e-5 T at 520 km). Bound,
    # with a factor 2 for the field's variation within an orbit: 4 |D| B_max / k = 1.9e-4
    # N m s (unsaturated: k |e| / B_min = 0.08 A m^2 < 0.2). No growth: the largest |h_w| in
    # the last orbit is within 25 % of that in the second (the Earth turns 24 deg per orbit
    # under it, so the field seen differs from orbit to orbit). Still pointing: the PD holds
    # the torque D x B (|.| <= 4.7e-7 N m, about x_b, y_b) at the static error
    # 2 |D x B| / Kp, Kp = 2 wn^2 I_xx: 1.4e-3 rad = 0.082 deg (forcing at ~2n << wn).
    # It starts on the nadir reference (z_b nadir, x_b on v: A_BO rows (0, -1, 0),
    # (0, 0, -1), (1, 0, 0) in the nadir-x frame), so no acquisition slew fills the wheels.
    d, b_max, k, wn = 0.01, 4.7e-5, 0.01, 0.1
    sc = wheel_sat(**{"fsw.controller": "pointing", "fsw.pointing.natural_frequency_rad_s": wn,
                      "fsw.pointing.damping_ratio": 0.7, "fsw.pointing.guidance.target": "nadir",
                      "fsw.pointing.dumping.enabled": True,
                      "fsw.pointing.dumping.gain_per_s": k,
                      "actuators.magnetorquer.max_dipole_am2": 0.2,
                      "environment.residual_dipole": True,
                      "spacecraft.residual_dipole_am2": [0.0, 0.0, d],
                      "initial.relative_to": "nadir-x-orbit",
                      "initial.q_bn": [-0.5, 0.5, -0.5, 0.5],  # on the reference
                      "simulation.step_s": 1.0, "fsw.period_s": 1.0,
                      "simulation.log_interval_s": 10.0, "simulation.duration_orbits": 5.0,
                      "simulation.duration_s": None})
    prep = prepare(sc)
    _, logs, _, _ = execute(prep, prep.initial_state(0))
    h = np.linalg.norm(logs["wheel_speed"] * 1e-5, axis=1)  # orthogonal wheels, J = 1e-5
    per_orbit = np.array_split(h, 5)
    assert h.max() < 4 * d * b_max / k
    assert per_orbit[-1].max() < 1.25 * per_orbit[1].max()
    assert np.all(logs["pointing_error_deg"][60:] < 0.082)
