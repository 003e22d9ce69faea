"""Torque-free motion and gravity-gradient libration, through the real attitude loop."""

import numpy as np
import pytest

from adcskit import run
from adcskit.constants import MU_EARTH
from adcskit.dynamics.quaternion import attitude_matrix
from adcskit.scenario import scenario_from_dict

A_KM = 7070.8


def scenario(inertia, w0, q0=(0, 0, 0, 1), duration_s=5920.8, step_s=0.1, log_s=10.0,
             gravity_gradient=False, raan=0.0):
    return scenario_from_dict({
        "epoch_utc": "2005-11-14T04:09:31Z",
        "spacecraft": {"inertia_kg_m2": inertia},
        "orbit": {"model": "kepler", "semi_major_axis_km": A_KM, "eccentricity": 0.0,
                  "inclination_deg": 98.18, "raan_deg": raan, "arg_perigee_deg": 0.0,
                  "true_anomaly_deg": 0.0},
        "environment": {"gravity_gradient": gravity_gradient},
        "initial": {"w_bn_body_rad_s": list(w0), "q_bn": list(q0)},
        "simulation": {"step_s": step_s, "duration_s": duration_s, "log_interval_s": log_s},
        "fsw": {"controller": "none"},
    })


def test_torque_free_conserves_momentum_and_energy_over_ten_orbits():
    I = np.diag([1.98e-3, 2.10e-3, 1.88e-3])
    ds = run(scenario(I.diagonal().tolist(), [0.25, -0.15, 0.15], duration_s=10 * 5920.8))
    w = ds["w_bn_body"].values
    A = np.asarray(attitude_matrix(ds["q_bn"].values))
    h_n = np.einsum("nji,nj->ni", A, w @ I)  # inertial angular momentum A^T I w
    energy = 0.5 * np.einsum("ni,ij,nj->n", w, I, w)
    drift_h = np.max(np.linalg.norm(h_n - h_n[0], axis=1)) / np.linalg.norm(h_n[0])
    drift_e = np.max(np.abs(energy - energy[0])) / energy[0]
    # 592,080 RK4 steps at 0.1 s with |w| h = 0.033. Measured: energy drift 1.0e-13 (round-off:
    # RK4 conserves this quadratic invariant to O(h^5) per step and the errors do not add up),
    # inertial momentum 2.8e-10 (the attitude's phase error, O((|w| h)^4) per radian turned).
    assert drift_h < 1e-9, drift_h
    assert drift_e < 1e-12, drift_e


def test_axisymmetric_body_matches_analytic_nutation():
    # I1 = I2 = It, I3: w3 constant, (w1, w2) rotates at lambda = (I3 - It) w3 / It in body axes.
    It, I3 = 2.0e-3, 1.2e-3
    w0 = np.array([0.05, 0.0, 0.3])
    lam = (I3 - It) * w0[2] / It
    errors = {}
    for h in (0.1, 0.05):
        ds = run(scenario([It, It, I3], w0, duration_s=2000.0, step_s=h, log_s=1.0))
        t, w = ds["time"].values, ds["w_bn_body"].values
        expected = np.stack([w0[0] * np.cos(lam * t), w0[0] * np.sin(lam * t),
                             np.full_like(t, w0[2])], -1)
        errors[h] = np.max(np.abs(w - expected))
        # inertial momentum fixed: the body z axis cones about h at the nutation angle
        A = np.asarray(attitude_matrix(ds["q_bn"].values))
        h_n = np.einsum("nji,nj->ni", A, w * [It, It, I3])
        theta = np.arccos(A[:, 2, :] @ h_n[0] / np.linalg.norm(h_n[0]))
        np.testing.assert_allclose(theta, np.arctan2(It * w0[0], I3 * w0[2]), atol=1e-10)
    # RK4 phase error of a rotation at rate lam: amplitude * lam t * (lam h)^4 / 120
    bound = w0[0] * abs(lam) * 2000.0 * (abs(lam) * 0.1) ** 4 / 120
    assert errors[0.1] < 1.5 * bound, (errors, bound)
    assert 14 < errors[0.1] / errors[0.05] < 18  # fourth order: halving h divides error by 16


@pytest.mark.parametrize("inertia", [[1.98e-3, 2.10e-3, 1.88e-3], [2.0, 3.0, 1.0]])
def test_gravity_gradient_pitch_libration_period(inertia):
    """Small pitch libration about the orbit normal: f_p = w0 sqrt(3 (I1 - I3) / I2)
    (Gießelmann 2006, eq. 2.38)."""
    from adcskit.dynamics.quaternion import quaternion_from_matrix, quaternion_multiply
    from adcskit.ephemeris.orbit import KeplerElements, kepler_orbit
    from adcskit.geometry import orbit_frame

    I1, I2, I3 = inertia
    n = np.sqrt(MU_EARTH / (A_KM * 1e3) ** 3)
    period = 2 * np.pi / (n * np.sqrt(3 * (I1 - I3) / I2))
    el = KeplerElements(A_KM * 1e3, 0.0, np.radians(98.18), 0.0, 0.0, 0.0)
    r, v = kepler_orbit(el, np.array([0.0]))
    A_on = orbit_frame(r, v, "compass1")[0]
    pitch0 = np.radians(1.0)
    q_on = quaternion_from_matrix(A_on)
    q_bo = np.array([0.0, np.sin(pitch0 / 2), 0.0, np.cos(pitch0 / 2)])  # about o2
    q_bn = np.asarray(quaternion_multiply(q_bo, q_on))
    w_bn = np.asarray(attitude_matrix(q_bo)) @ np.array([0.0, -n, 0.0])  # w_oi = -w0 o2
    ds = run(scenario(inertia, w_bn, q_bn, duration_s=3.2 * period, step_s=0.5, log_s=5.0,
                      gravity_gradient=True))
    t = ds["time"].values
    r, v = kepler_orbit(el, t)
    A_bo = np.asarray(attitude_matrix(ds["q_bn"].values)) @ np.swapaxes(
        orbit_frame(r, v, "compass1"), 1, 2)
    pitch = np.arcsin(np.clip(-A_bo[:, 0, 2], -1, 1))  # rotation about b2/o2
    up = np.nonzero((pitch[:-1] < 0) & (pitch[1:] >= 0))[0]
    crossings = t[up] - pitch[up] * (t[up + 1] - t[up]) / (pitch[up + 1] - pitch[up])
    measured = np.mean(np.diff(crossings))
    assert len(crossings) >= 3
    assert abs(measured / period - 1) < 0.01, (measured, period)


def test_wheel_momentum_exchange_conserves_total_momentum():
    """I w' = -w x (I w + h_w) + tau - h_w': with tau = 0 the inertial total momentum
    A^T (I w + h_w) is constant while a wheel spins up at constant h_w'."""
    import jax.numpy as jnp

    from adcskit.dynamics.quaternion import attitude_matrix as A_of_q
    from adcskit.dynamics.rigid_body import attitude_derivative, rk4_step

    I = jnp.diag(jnp.array([22.97, 7.78, 23.19]))
    Iinv = jnp.linalg.inv(I)
    h_dot = jnp.array([2e-3, -1e-3, 0.0])

    def f(t, x):
        q, w, h = x
        dq, dw = attitude_derivative(I, Iinv, q, w, jnp.zeros(3), h, h_dot)
        return dq, dw, h_dot

    x = (jnp.array([0.1, 0.2, 0.3, 0.9]) / jnp.linalg.norm(jnp.array([0.1, 0.2, 0.3, 0.9])),
         jnp.array([0.01, -0.02, 0.03]), jnp.array([0.0, 0.1, 0.0]))
    total0 = A_of_q(x[0]).T @ (I @ x[1] + x[2])
    for k in range(2000):
        x = rk4_step(f, k * 0.1, x, 0.1)
    total = A_of_q(x[0]).T @ (I @ x[1] + x[2])
    np.testing.assert_allclose(total, total0, rtol=0, atol=1e-12 * float(jnp.linalg.norm(total0)))
    assert float(jnp.linalg.norm(x[2] - jnp.array([0.4, -0.1, 0.0]))) < 1e-12
