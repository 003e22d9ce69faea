import jax.numpy as jnp
import numpy as np
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from adcskit.dynamics.quaternion import (
    attitude_matrix,
    cross_matrix,
    quaternion_derivative,
    quaternion_from_axis_angle,
    quaternion_from_matrix,
    quaternion_multiply,
)

rng = np.random.default_rng(1)


def random_quaternions(n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_attitude_matrix_is_scipy_passive_rotation():
    # scipy's scalar-last quaternion gives the active rotation R; A_BN is its transpose.
    q = random_quaternions(200)
    A = np.asarray(attitude_matrix(jnp.asarray(q)))
    R = Rotation.from_quat(q).as_matrix()
    np.testing.assert_allclose(A, np.swapaxes(R, 1, 2), atol=1e-14)


def test_rotation_about_z_maps_inertial_x_into_body():
    # Body frame rotated by +30 deg about z: the inertial x axis has body components
    # (cos 30, -sin 30, 0).
    A = attitude_matrix(quaternion_from_axis_angle([0, 0, 1], np.radians(30)))
    np.testing.assert_allclose(A @ np.array([1.0, 0, 0]), [np.cos(np.pi / 6), -0.5, 0], atol=1e-15)


def test_cross_matrix():
    a, b = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(cross_matrix(jnp.asarray(a)) @ b, np.cross(a, b), atol=1e-15)


def test_composition_and_matrix_round_trip():
    p, q = random_quaternions(50), random_quaternions(50)
    Apq = attitude_matrix(quaternion_multiply(jnp.asarray(p), jnp.asarray(q)))
    np.testing.assert_allclose(Apq, attitude_matrix(p) @ attitude_matrix(q), atol=1e-14)
    qq = np.asarray(quaternion_from_matrix(attitude_matrix(jnp.asarray(q))))
    np.testing.assert_allclose(qq, q * np.sign(q[:, 3:]), atol=1e-14)
    assert np.all(qq[:, 3] >= 0)


def test_kinematics_match_matrix_exponential():
    # Constant body rate: A(t) = exp(-[w x] t) A(0); q' = 1/2 Omega q must reproduce it.
    w = np.array([0.3, -0.2, 0.5])
    q = jnp.asarray(random_quaternions(1)[0])
    h, n = 1e-3, 2000
    A0 = attitude_matrix(q)
    for _ in range(n):  # RK4 on the kinematics alone
        k1 = quaternion_derivative(q, w)
        k2 = quaternion_derivative(q + 0.5 * h * k1, w)
        k3 = quaternion_derivative(q + 0.5 * h * k2, w)
        k4 = quaternion_derivative(q + h * k3, w)
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    expected = expm(-np.asarray(cross_matrix(jnp.asarray(w))) * h * n) @ np.asarray(A0)
    np.testing.assert_allclose(attitude_matrix(q), expected, atol=1e-12)


def test_host_vectors_are_computed_in_numpy_with_the_same_bits():
    """A single quaternion or vector that is not a JAX array goes through NumPy (no kernel to
    compile while a model is built) and gives the bits of the JAX computation; arrays of
    them stay JAX."""
    q = random_quaternions(1000)
    for f, xs in [(attitude_matrix, q), (cross_matrix, q[:, :3])]:
        assert not isinstance(f(xs), np.ndarray), f.__name__
        for x in xs:
            host, device = f(x), f(jnp.asarray(x))
            assert type(host) is np.ndarray and not isinstance(device, np.ndarray)
            np.testing.assert_array_equal(host, np.asarray(device), err_msg=f.__name__)
