import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from adcskit.dynamics.quaternion import attitude_matrix, quaternion_from_axis_angle
from adcskit.fsw.filters import (
    butterworth,
    orthonormalise,
    rate_from_attitude_matrices,
    rate_from_quaternions,
)


def amplitude_db(f, w, ts, periods=40):
    t = np.arange(0, periods * 2 * np.pi / w, ts)
    _, y = jax.lax.scan(f.step, f.init(0.0), jnp.asarray(np.sin(w * t)))
    y = np.asarray(y)[len(t) // 2:]
    return 20 * np.log10((y.max() - y.min()) / 2)


@pytest.mark.parametrize("order, wc, ts", [(1, 0.06, 1 / 30), (2, 0.5, 1 / 30), (1, 1.0, 1 / 30),
                                           (3, 0.2, 0.5), (4, 0.05, 1.0)])
def test_butterworth_is_3db_down_at_its_cutoff(order, wc, ts):
    f = butterworth(order, wc, ts)
    assert amplitude_db(f, wc, ts) == pytest.approx(-3.0103, abs=0.1)
    # pass band flat, stop band rolling off at 20 dB/decade per order
    assert amplitude_db(f, wc / 20, ts, periods=4) == pytest.approx(0.0, abs=0.1)
    assert amplitude_db(f, 10 * wc, ts, periods=400) < -20 * order + 1.0


def test_butterworth_filters_vectors_and_matrices_and_starts_at_rest():
    f = butterworth(2, 0.5, 1 / 30)
    A = np.asarray(attitude_matrix(quaternion_from_axis_angle([1, 2, 3], 0.4)))
    z = f.init(A)
    z, y = f.step(z, jnp.asarray(A))
    np.testing.assert_allclose(y, A, atol=1e-14)  # constant input: output equals input
    rng = np.random.default_rng(0)
    noisy = A + 0.01 * rng.normal(size=(3000, 3, 3))
    _, ys = jax.lax.scan(f.step, z, jnp.asarray(noisy))
    R = np.asarray(orthonormalise(ys))
    eye = np.broadcast_to(np.eye(3), R.shape)
    np.testing.assert_allclose(np.einsum("nij,nkj->nik", R, R), eye, atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)
    err_raw = np.linalg.norm(noisy - A, axis=(1, 2))[500:].mean()
    err_f = np.linalg.norm(R - A, axis=(1, 2))[500:].mean()
    assert err_f < 0.2 * err_raw


def test_cutoff_above_nyquist_is_refused():
    with pytest.raises(ValueError, match="cutoff_rad_s"):
        butterworth(2, 100.0, 0.1)


def test_rates_from_successive_attitudes():
    w = np.array([0.01, -0.02, 0.015])
    ts = 0.1
    A0 = Rotation.from_rotvec([0.3, 0.1, -0.2]).as_matrix().T
    # A(t + Ts) = exp(-[w x] Ts) A(t)
    A1 = Rotation.from_rotvec(w * ts).as_matrix().T @ A0
    w_est = np.asarray(rate_from_attitude_matrices(jnp.asarray(A0), jnp.asarray(A1), ts))
    np.testing.assert_allclose(w_est, w, rtol=0, atol=np.linalg.norm(w) ** 2 * ts)
    from adcskit.dynamics.quaternion import quaternion_from_matrix

    q0, q1 = quaternion_from_matrix(jnp.asarray(A0)), quaternion_from_matrix(jnp.asarray(A1))
    w_q = np.asarray(rate_from_quaternions(q0, q1, ts))
    np.testing.assert_allclose(w_q, w, rtol=0, atol=np.linalg.norm(w) ** 2 * ts)
    # and the sign of q does not matter
    np.testing.assert_allclose(rate_from_quaternions(-q0, q1, ts), w_q, atol=1e-15)
