import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from adcskit.fsw.control import (
    K_LQR_COMPASS1,
    allocate_magnetorquers,
    allocate_magnetorquers_and_wheels,
    lqr_dipole,
    normalised_bdot_dipole,
    pd_tracking_torque,
)
from adcskit.synthesis.default_gains import normalised_bdot_gain

rng = np.random.default_rng(5)


@pytest.mark.parametrize("bx", [3e-5, 2e-6])  # x wheel, then y wheel (|B_x| < 1e-5 T)
def test_allocation_to_magnetorquers_and_wheels_produces_the_torque(bx):
    for _ in range(20):
        b = np.array([bx, *rng.normal(size=2) * 3e-5])
        M = rng.normal(size=3) * 1e-4
        D, h_dot = (np.asarray(x) for x in allocate_magnetorquers_and_wheels(jnp.asarray(M),
                                                                            jnp.asarray(b)))
        produced = np.cross(D, b) - np.array([h_dot[0], h_dot[1], 0.0])
        np.testing.assert_allclose(produced, M, rtol=1e-9, atol=1e-18)
        if abs(bx) >= 1e-5:
            assert D[0] == 0 and h_dot[1] == 0  # x wheel and D_y, D_z (eq. 47)
        else:
            assert D[1] == 0 and h_dot[0] == 0  # y wheel and D_x, D_z (eq. 48)


def test_magnetorquer_only_allocation_gives_the_perpendicular_torque():
    b = rng.normal(size=3) * 3e-5
    M = rng.normal(size=3) * 1e-5
    m = np.asarray(allocate_magnetorquers(jnp.asarray(M), jnp.asarray(b)))
    perp = M - (M @ b) / (b @ b) * b
    np.testing.assert_allclose(np.cross(m, b), perp, rtol=1e-10)
    assert abs(m @ b) < 1e-12 * np.linalg.norm(m) * np.linalg.norm(b)


def test_pd_tracking_error_and_torque():
    # a small rotation alpha of B from L: A_BL = I - [alpha x]: eps = 2 alpha
    alpha = np.array([0.01, -0.02, 0.005])
    A_bl = Rotation.from_rotvec(alpha).as_matrix().T
    M, eps, w_bl = pd_tracking_torque(jnp.asarray(A_bl), jnp.asarray(A_bl @ [0, 0, 1e-3]),
                                      jnp.array([0.0, 0.0, 1e-3]), 0.001, 0.6)
    np.testing.assert_allclose(eps, 2 * alpha, rtol=1e-3)
    np.testing.assert_allclose(w_bl, 0.0, atol=1e-18)
    np.testing.assert_allclose(M, -0.001 * np.asarray(eps), rtol=1e-12)


def test_normalised_bdot():
    # k_w = 2 n (1 + sin xi) I_min (eq. 36) for the stowed microsat at 6851 km
    n = np.sqrt(3.986004418e14 / 6851e3**3)
    assert float(normalised_bdot_gain(n, np.pi / 2, 8.1667)) == pytest.approx(4 * n * 8.1667)
    b = jnp.array([2e-5, -3e-5, 1e-5])
    d = jnp.array([1e-3, 2e-3, 0.0])
    np.testing.assert_allclose(normalised_bdot_dipole(d, jnp.linalg.norm(b), 0.0363),
                               -0.0363 / np.linalg.norm(b) * np.asarray(d), rtol=1e-14)


def test_lqr_dipole():
    q = jnp.array([0.01, -0.02, 0.03, 1.0])
    qd = jnp.array([1e-4, 0.0, -2e-4, 0.0])
    b = jnp.array([2e-5, -1e-5, 3e-5])
    u = -np.asarray(K_LQR_COMPASS1) @ np.concatenate([q[:3], qd[:3]])
    np.testing.assert_allclose(lqr_dipole(K_LQR_COMPASS1, q, qd, b), np.cross(u, b), rtol=1e-12)
    mp = jnp.array([4e-5, 6e-6, -4e-5])  # Table 7.3
    np.testing.assert_allclose(lqr_dipole(K_LQR_COMPASS1, q, qd, b, mp),
                               np.cross(u, b) - mp, rtol=1e-12)
    np.testing.assert_allclose(lqr_dipole(K_LQR_COMPASS1, q, qd, b, normalise=True),
                               np.cross(u, b) / np.linalg.norm(b), rtol=1e-12)
