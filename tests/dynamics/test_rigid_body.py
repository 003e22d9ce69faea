"""Torque-free motion and gravity-gradient libration, through the real attitude loop."""

import numpy as np
import pytest

from adcskit import run
from adcskit.constants import MU_EARTH
from adcskit.dynamics.quaternion import attitude_matrix
from adcskit.scenario import scenario_from_dict

A_KM = 7070.8


def scenario(inertia, w0, q0=(0, 0, 0, 1), duration_s=5920.8, step_s=0.1, log_s=10.0,
             gravity_gradient=False, raan=0.0, momentum_form=True, kinematics="quaternion"):
    """A free body; momentum_form=False integrates w by Euler's equation instead of H_N (the
    loop's rate form, ``dynamics.wheel_gyroscopic = false``: without wheels the same ODE)."""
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
        "dynamics": {"wheel_gyroscopic": momentum_form, "kinematics": kinematics},
    })


def rotation_angle(A, B):
    """The angle [rad] of the rotation A B^T, per sample (accurate for small angles)."""
    R = np.einsum("nij,nkj->nik", A, B)
    vee = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], -1)
    return np.arcsin(np.clip(np.linalg.norm(vee, axis=-1) / 2, 0, 1))


def momentum_and_energy(ds, I):
    """(w, A_bn, H_N = A^T I w, E = 1/2 w^T I w) per sample."""
    w = ds["w_bn_body"].values
    A = np.asarray(attitude_matrix(ds["q_bn"].values))
    return w, A, np.einsum("nji,nj->ni", A, w @ I), 0.5 * np.einsum("ni,ij,nj->n", w, I, w)


def relative_drift(x):
    """max_t |x(t) - x(0)| / |x(0)| of a scalar or vector series."""
    d = np.abs(x - x[0]) if x.ndim == 1 else np.linalg.norm(x - x[0], axis=-1)
    return d.max() / np.linalg.norm(x[0])


def test_torque_free_conserves_momentum_and_energy_over_ten_orbits(momentum_roundoff):
    I = np.diag([1.98e-3, 2.10e-3, 1.88e-3])
    runs = {form: momentum_and_energy(run(scenario(
        I.diagonal().tolist(), [0.25, -0.15, 0.15], duration_s=10 * 5920.8,
        momentum_form=form)), I) for form in (True, False)}
    n_steps = 592080  # RK4 steps at 0.1 s, |w| h = 0.033
    _, A, h_n, energy = runs[True]
    w, A_r, h_r, energy_r = runs[False]
    # the rate form (Euler's equation for w). Measured: energy drift 1.0e-13 (round-off: RK4
    # conserves this quadratic invariant to O(h^5) per step and the errors do not add up),
    # inertial momentum 2.8e-10 (the attitude's phase error, O((|w| h)^4) per radian turned).
    assert relative_drift(h_r) < 1e-9, relative_drift(h_r)
    assert relative_drift(energy_r) < 1e-12, relative_drift(energy_r)
    # the momentum form keeps H_N to round-off ...
    assert relative_drift(h_n) <= momentum_roundoff(n_steps, I), relative_drift(h_n)
    # ... and its energy E = 1/2 H_b^T I^-1 H_b (H_b = A H_N) carries the attitude's error
    # instead, through the direction of H_b alone (a rotation about H_b leaves E): tilting H_b
    # by dphi and changing |H| by dH moves E, to first order, by at most |w x H_b| dphi +
    # w.H_b dH / |H|, i.e. dE / E <= 2 tan(w, H_b) dphi + 2 dH / |H|. Against the rate
    # form's run (1e-12: the second order, ~dphi^2, and the round-off of E). Measured: H_N
    # 2.2e-11; E 1.3e-9 where this bound reaches 3.8e-6 (most of the 3.5e-5 rad tilt between
    # the two runs runs along the polhode, which keeps E).
    h_b = w @ I
    tilt = angle_between(np.einsum("nij,nj->ni", A, h_n), h_b)
    dh = np.linalg.norm(h_n - h_r, axis=1) / np.linalg.norm(h_r[0])
    first_order = 2 * np.tan(angle_between(w, h_b)) * tilt + 2 * dh
    assert np.all(np.abs(energy - energy_r) / energy[0] <= first_order + 1e-12)


def test_euler_angles_keep_the_momentum_to_round_off_across_set_switches(momentum_roundoff):
    # the momentum form with A_bn from the 312/313 angles (Pareschi §5): a tumble through the
    # singularities switches the set, each switch through the attitude matrix, which round-off
    # alone may move, so H_N stays within the same bound as with quaternions. Measured: 1.7e-14
    # (the rate form: 5.1e-3; at |w| h = 0.1 near the singularities the angles' truncation
    # error is large, and the momentum form moves it from H_N into w: energy 5.4e-4 here)
    I = np.diag([0.02, 0.03, 0.045])
    ds = run(scenario(I.diagonal().tolist(), [1.0, 0.05, 0.3], duration_s=300.0, step_s=0.1,
                      log_s=1.0, kinematics="euler-312-313"))
    assert np.count_nonzero(np.diff(ds["euler_set"].values)) >= 4  # it did switch
    _, _, h_n, _ = momentum_and_energy(ds, I)
    assert relative_drift(h_n) <= momentum_roundoff(3000, I), relative_drift(h_n)


def angle_between(a, b):
    """The angle [rad] between the vectors, per sample (accurate for small angles too)."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.einsum("ni,ni->n", a, b))


def test_axisymmetric_body_matches_analytic_nutation():
    # I1 = I2 = It, I3: w3 constant, (w1, w2) rotates at lam = (I3 - It) w3 / It in body axes;
    # the attitude is A(t) = R(b3, -lam t) R(h, phi' t) A0: a spin about b3 and a precession at
    # phi' = |H| / It about the inertial momentum h (frame rotations; here A0 = 1)
    It, I3 = 2.0e-3, 1.2e-3
    I = np.diag([It, It, I3])
    w0 = np.array([0.05, 0.0, 0.3])
    lam = (I3 - It) * w0[2] / It
    H = I @ w0
    for momentum_form in (True, False):
        errors, attitude_errors = {}, {}
        # h and h/2 where the truncation error is far above the round-off the 2000 s run
        # accumulates: at h = 0.025 the momentum form's attitude error is 4.3e-9 rad where the
        # h^4 law of the coarser steps predicts 1.1e-9 (20,000 more steps of rounding), which
        # already moves the ratio of h = 0.1 and 0.05 by ~10 %; at h = 0.2 and 0.1 the errors
        # (5e-6, 3e-7 rad) are a hundred times that floor
        for h in (0.2, 0.1):
            ds = run(scenario([It, It, I3], w0, duration_s=2000.0, step_s=h, log_s=1.0,
                              momentum_form=momentum_form))
            t, w = ds["time"].values, ds["w_bn_body"].values
            expected = np.stack([w0[0] * np.cos(lam * t), w0[0] * np.sin(lam * t),
                                 np.full_like(t, w0[2])], -1)
            errors[h] = np.max(np.abs(w - expected))
            A = np.asarray(attitude_matrix(ds["q_bn"].values))
            exact = frame_rotation([0.0, 0.0, 1.0], -lam * t) @ frame_rotation(
                H / np.linalg.norm(H), np.linalg.norm(H) / It * t)
            attitude_errors[h] = rotation_angle(A, exact).max()
            # inertial momentum fixed: the body z axis cones about h at the nutation angle
            h_n = np.einsum("nji,nj->ni", A, w * [It, It, I3])
            theta = np.arccos(A[:, 2, :] @ h_n[0] / np.linalg.norm(h_n[0]))
            np.testing.assert_allclose(theta, np.arctan2(It * w0[0], I3 * w0[2]), atol=1e-10)
        if momentum_form:
            # w = I^-1 A H_N with H_N exact to round-off: the rate is as good as the attitude,
            # |dw| <= |I^-1| |H| dtheta (1e-12: round-off of the logged values)
            bound = np.linalg.norm(H) / I3 * attitude_errors[0.1] + 1e-12
        else:
            # w by Euler's equation: RK4 phase error of a rotation at rate lam, amplitude *
            # lam t * (lam h)^4 / 120 (an estimate: 1.5 times it)
            bound = 1.5 * w0[0] * abs(lam) * 2000.0 * (abs(lam) * 0.1) ** 4 / 120
        assert errors[0.1] < bound, (momentum_form, errors, bound)
        # fourth order: halving h divides the errors by 16
        assert 14 < errors[0.2] / errors[0.1] < 18, (momentum_form, errors)
        assert 14 < attitude_errors[0.2] / attitude_errors[0.1] < 18, (momentum_form,
                                                                        attitude_errors)


def frame_rotation(axis, angle):
    """The frame rotation matrices about a fixed unit axis by the angles [rad] (n, 3, 3)."""
    u = np.asarray(axis)
    c, s = np.cos(angle)[:, None, None], np.sin(angle)[:, None, None]
    cross = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return c * np.eye(3) + (1 - c) * np.outer(u, u) - s * cross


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
