import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import least_squares, minimize
from scipy.spatial.transform import Rotation

from adcskit.dynamics.quaternion import attitude_matrix
from adcskit.fsw.determination import q_method, quest, svd_method, triad

SOLVERS = [quest, q_method, svd_method]
rng = np.random.default_rng(42)


def random_case(n=3, noise=0.0, n_cases=1):
    q = rng.normal(size=(n_cases, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q *= np.sign(q[:, 3:])
    r = rng.normal(size=(n_cases, n, 3))
    r /= np.linalg.norm(r, axis=-1, keepdims=True)
    b = np.einsum("cij,cnj->cni", np.asarray(attitude_matrix(jnp.asarray(q))), r)
    b = b + noise * rng.normal(size=b.shape)
    b /= np.linalg.norm(b, axis=-1, keepdims=True)
    return q, b, r


def angle_between(q1, q2):
    """Rotation angle of the error quaternion q2^-1 (x) q1, computed without acos round-off."""
    from adcskit.dynamics.quaternion import quaternion_conjugate, quaternion_multiply

    e = np.asarray(quaternion_multiply(jnp.asarray(q1), quaternion_conjugate(jnp.asarray(q2))))
    return 2 * np.arctan2(np.linalg.norm(e[..., :3], axis=-1), np.abs(e[..., 3]))


def loss(A, b, r, w):
    return 0.5 * np.sum(w * np.sum((b - r @ A.T) ** 2, -1))


@pytest.mark.parametrize("solver", SOLVERS)
def test_noise_free_attitude_is_recovered(solver):
    q, b, r = random_case(n=4, n_cases=200)
    w = rng.uniform(0.1, 1.0, size=(200, 4))
    q_est, valid = solver(jnp.asarray(b), jnp.asarray(r), jnp.asarray(w))
    assert bool(np.all(valid))
    q_est = np.asarray(q_est)
    # the scalar part may be ~0 for near-180 deg cases: compare attitudes, not signs
    assert angle_between(q_est, q).max() < 1e-8
    assert np.all(q_est[:, 3] >= 0)


def brute_force_quaternion(b, r, w):
    """Minimise the loss over rotation vectors from several starts, then polish the residuals
    by least squares; independent of the attitude profile matrix."""
    def J(v):
        return loss(Rotation.from_rotvec(v).as_matrix().T, b, r, w)

    def residuals(v):
        return (np.sqrt(w)[:, None] * (b - r @ Rotation.from_rotvec(v).as_matrix())).ravel()

    best = min((minimize(J, rng.normal(size=3), method="BFGS") for _ in range(4)),
               key=lambda o: o.fun)
    polished = least_squares(residuals, best.x, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    return Rotation.from_rotvec(polished.x).as_quat()  # scipy's R^T is our A(q) of that q


@pytest.mark.parametrize("solver", SOLVERS)
def test_solvers_match_a_brute_force_minimisation_with_noise(solver):
    for _ in range(20):
        _, b, r = random_case(n=3, noise=0.01)
        b, r = b[0], r[0]
        w = rng.uniform(0.1, 1.0, size=3)
        q_est, valid = solver(jnp.asarray(b), jnp.asarray(r), jnp.asarray(w))
        assert bool(valid)
        assert angle_between(np.asarray(q_est), brute_force_quaternion(b, r, w)) < 1e-8


def test_statistically_consistent_with_noise():
    """QUEST covariance (Shuster 1981): P = (sum_k sigma_k^-2 (I - b_k b_k^T))^-1 for the
    rotation-error vector; Monte Carlo over 2000 random attitudes."""
    n_cases, sigma = 2000, np.array([1e-3, 3e-3, 5e-3])
    q, b0, r = random_case(n=3, n_cases=n_cases)
    b = b0 + sigma[None, :, None] * rng.normal(size=b0.shape)
    b /= np.linalg.norm(b, axis=-1, keepdims=True)
    w = 1 / sigma**2
    w = np.broadcast_to(w / w.sum(), (n_cases, 3))
    results = {}
    for solver in SOLVERS:
        q_est = np.asarray(solver(jnp.asarray(b), jnp.asarray(r), jnp.asarray(w))[0])
        # error rotation in body axes: A_est A_true^T = I - [dtheta x]
        A_e = np.asarray(attitude_matrix(jnp.asarray(q_est)))
        A_t = np.asarray(attitude_matrix(jnp.asarray(q)))
        E = A_e @ np.swapaxes(A_t, 1, 2)
        dtheta = 0.5 * np.stack([E[:, 1, 2] - E[:, 2, 1], E[:, 2, 0] - E[:, 0, 2],
                                 E[:, 0, 1] - E[:, 1, 0]], -1)
        info = np.einsum("k,cij->cij", 1 / sigma**2, np.zeros((n_cases, 3, 3)))
        info = sum((np.eye(3) - np.einsum("ci,cj->cij", b0[:, k], b0[:, k])) / sigma[k] ** 2
                   for k in range(3))
        # normalised estimation error squared: E[dtheta^T P^-1 dtheta] = 3
        nees = np.einsum("ci,cij,cj->c", dtheta, info, dtheta)
        results[solver.__name__] = nees.mean()
        assert nees.mean() == pytest.approx(3.0, rel=0.1)
    assert np.ptp(list(results.values())) < 1e-6


def test_triad_is_exact_for_noise_free_pairs_and_trusts_the_first():
    q, b, r = random_case(n=2, n_cases=100)
    q_est, valid = triad(jnp.asarray(b), jnp.asarray(r))
    assert bool(np.all(valid)) and angle_between(np.asarray(q_est), q).max() < 1e-8
    # noise on the second vector only: the first observation is still matched exactly
    b2 = b.copy()
    b2[:, 1] += 0.01 * rng.normal(size=(100, 3))
    q_est = np.asarray(triad(jnp.asarray(b2), jnp.asarray(r))[0])
    A = np.asarray(attitude_matrix(jnp.asarray(q_est)))
    np.testing.assert_allclose(np.einsum("cij,cj->ci", A, r[:, 0]), b[:, 0], atol=1e-12)


@pytest.mark.parametrize("solver", SOLVERS + [lambda b, r, w: triad(b, r)])
def test_degenerate_inputs_are_flagged_without_nan(solver):
    _, b, r = random_case(n=3)
    b, r = b[0], r[0]
    cases = [
        (np.stack([b[0]] * 3), np.stack([r[0]] * 3), np.ones(3)),  # parallel vectors
        (np.stack([b[0], -b[0], b[0]]), np.stack([r[0], -r[0], r[0]]), np.ones(3)),
        (b, r, np.zeros(3)),  # zero weights
        (b, r, np.array([1.0, 0.0, 0.0])),  # a single weighted vector
    ]
    for bb, rr, ww in cases[: (2 if solver not in SOLVERS else 4)]:
        q_est, valid = solver(jnp.asarray(bb), jnp.asarray(rr), jnp.asarray(ww))
        assert not bool(valid)
        assert np.all(np.isfinite(np.asarray(q_est)))


def test_batched_and_jitted():
    q, b, r = random_case(n=3, n_cases=16)
    w = jnp.ones((16, 3))
    out = jax.jit(jax.vmap(quest))(jnp.asarray(b), jnp.asarray(r), w)
    assert angle_between(np.asarray(out[0]), q).max() < 1e-8
