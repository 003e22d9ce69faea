"""312/313 Euler kinematics with singularity switching against the quaternion truth."""

import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from adcskit import run
from adcskit.dynamics import euler
from adcskit.dynamics.quaternion import attitude_matrix
from adcskit.scenario import scenario_from_dict


def test_matrices_and_inverse_conversions():
    rng = np.random.default_rng(0)
    for _ in range(50):
        s = rng.uniform([-np.pi, -1.4, -np.pi], [np.pi, 1.4, np.pi])
        A = euler.matrix_312(jnp.asarray(s))
        # passive 3-1-2 frame rotations equal the transpose of scipy's intrinsic 'ZXY'
        R = Rotation.from_euler("ZXY", s).as_matrix().T
        np.testing.assert_allclose(A, R, atol=1e-14)
        np.testing.assert_allclose(euler.angles_312(A), s, atol=1e-12)
        s313 = rng.uniform([-np.pi, 0.2, -np.pi], [np.pi, 2.9, np.pi])
        np.testing.assert_allclose(euler.angles_313(euler.matrix_313(jnp.asarray(s313))), s313,
                                   atol=1e-12)


def test_rates_match_the_attitude_matrix_derivative():
    # A' = -[w x] A for both sets: check by finite differences of A(s + s' dt)
    rng = np.random.default_rng(1)
    from adcskit.dynamics.quaternion import cross_matrix

    for matrix, rates in ((euler.matrix_312, euler.rates_312),
                          (euler.matrix_313, euler.rates_313)):
        s = jnp.asarray(rng.uniform([-1, 0.3, -1], [1, 1.2, 1]))
        w = jnp.asarray(rng.normal(size=3))
        dt = 1e-6
        dA = (matrix(s + rates(s, w) * dt) - matrix(s - rates(s, w) * dt)) / (2 * dt)
        np.testing.assert_allclose(dA, -cross_matrix(w) @ matrix(s), atol=1e-8)


def scenario(kinematics, w0, duration_s=400.0):
    return scenario_from_dict({
        "epoch_utc": "2005-11-14T04:09:31Z",
        "spacecraft": {"inertia_kg_m2": [1.98e-3, 2.10e-3, 1.88e-3]},
        "orbit": {"model": "kepler", "semi_major_axis_km": 7070.8, "eccentricity": 0.0,
                  "inclination_deg": 98.18, "raan_deg": 0.0, "arg_perigee_deg": 0.0,
                  "true_anomaly_deg": 0.0},
        "environment": {"gravity_gradient": True},
        "dynamics": {"kinematics": kinematics, "euler_switch_tolerance": 0.2},
        "initial": {"w_bn_body_rad_s": w0, "euler_312_deg": [0.0, 0.0, 0.0]},
        "simulation": {"step_s": 0.05, "duration_s": duration_s, "log_interval_s": 0.5},
        "fsw": {"controller": "none"},
    })


@pytest.mark.parametrize("w0", [[0.02, 0.0, 0.0], [0.02, -0.013, 0.017]])
def test_switching_through_the_singularities_agrees_with_quaternions(w0):
    # Rolling about x drives theta_312 through 90 deg and theta_313 through 180 deg.
    ds_e = run(scenario("euler-312-313", w0))
    ds_q = run(scenario("quaternion", w0))
    sets = ds_e["euler_set"].values
    assert 0 < sets.sum() < len(sets) and np.count_nonzero(np.diff(sets)) >= 2  # both ways
    assert np.isfinite(ds_e["euler_angles"].values).all()
    A_e = np.asarray(attitude_matrix(ds_e["q_bn"].values))
    A_q = np.asarray(attitude_matrix(ds_q["q_bn"].values))
    # rotation angle between the two attitudes: |A_e - A_q|_F = 2 sqrt(2) sin(angle / 2)
    err = 2 * np.arcsin(np.linalg.norm(A_e - A_q, axis=(1, 2)) / (2 * np.sqrt(2)))
    assert err.max() < 1e-9, err.max()
    np.testing.assert_allclose(ds_e["w_bn_body"].values, ds_q["w_bn_body"].values, atol=1e-12)
