"""The velocity guidance target: the boresight settles on the orbit velocity."""

import numpy as np

from adcskit.constants import MU_EARTH
from adcskit.dynamics.quaternion import attitude_matrix, quaternion_from_axis_angle
from adcskit.simulate import execute, prepare


def test_velocity_target_puts_the_boresight_along_the_velocity(wheel_sat):
    # Boresight -y_b on v, +x_b towards nadir: on a circular orbit that reference is the
    # nadir-x orbit frame (x nadir, z orbit normal, y = z x x = -v_hat), so a start 5 deg
    # off it about (1, 1, 1), at rest in that frame, is a pure initial error theta0 with no
    # rate error. Kp = 2 wn^2 I, Kd = 2 zeta wn I with the
    # gyroscopic terms cancelled make each component of q_E obey the same second-order
    # equation, so the error angle stays below theta0 e^(-zeta wn t) / sqrt(1 - zeta^2); the
    # boresight angle is at most the attitude error. Allowances, as in the principal-axis
    # test: 0.5 % of theta0 for the 0.1 s torque hold and sin(theta/2) ~ theta/2. The
    # velocity is the independent two-body circular solution, v(t) = v (-sin u P + cos u Q),
    # u = n t, P = x, Q = (0, cos i, sin i) (raan = arg_perigee = true anomaly = 0).
    wn, zeta, theta0 = 0.1, 0.7, 5.0
    q0 = quaternion_from_axis_angle(np.ones(3) / np.sqrt(3), np.radians(theta0))
    sc = wheel_sat(**{"fsw.controller": "pointing", "fsw.pointing.natural_frequency_rad_s": wn,
                      "fsw.pointing.damping_ratio": zeta,
                      "fsw.pointing.guidance.target": "velocity",
                      "fsw.pointing.guidance.boresight_body": [0.0, -1.0, 0.0],
                      "fsw.pointing.guidance.secondary_body": [1.0, 0.0, 0.0],
                      "fsw.pointing.guidance.secondary_target": "nadir",
                      "initial.relative_to": "nadir-x-orbit",
                      "initial.q_bn": np.asarray(q0).tolist(),
                      "simulation.duration_s": 150.0})
    prep = prepare(sc)
    _, logs, _, _ = execute(prep, prep.initial_state(0))
    t = np.arange(len(logs["q_bn"])) * 1.0
    a = sc.orbit.semi_major_axis_km * 1e3
    n, inc = np.sqrt(MU_EARTH / a**3), np.radians(sc.orbit.inclination_deg)
    u = n * t
    v_hat = (-np.sin(u)[:, None] * [1.0, 0.0, 0.0]
             + np.cos(u)[:, None] * [0.0, np.cos(inc), np.sin(inc)])
    boresight = np.stack([np.asarray(attitude_matrix(q)).T @ [0.0, -1.0, 0.0]
                          for q in logs["q_bn"]])
    angle = np.degrees(np.arccos(np.clip(np.sum(boresight * v_hat, axis=1), -1.0, 1.0)))
    envelope = theta0 * np.exp(-zeta * wn * t) / np.sqrt(1 - zeta**2) + 5e-3 * theta0
    assert angle[0] > 1.0  # it starts off the velocity
    assert np.all(angle <= envelope)
    assert angle[-1] < 5e-3 * theta0
