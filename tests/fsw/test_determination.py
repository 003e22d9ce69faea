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


def small_rotation_case(noise_rad, n_cases=100, n=2):
    """Two observations in random directions, attitudes within 60 deg of the reference so
    that QUEST keeps the unrotated frame; isotropic noise on b."""
    local = np.random.default_rng(7)
    rv = local.normal(size=(n_cases, 3))
    rv *= np.radians(local.uniform(5, 60, n_cases) / np.linalg.norm(rv, axis=1))[:, None]
    A = Rotation.from_rotvec(rv).as_matrix().transpose(0, 2, 1)  # b = A r
    r = local.normal(size=(n_cases, n, 3))
    r /= np.linalg.norm(r, axis=-1, keepdims=True)
    b = np.einsum("cij,cnj->cni", A, r) + noise_rad * local.normal(size=(n_cases, n, 3))
    b /= np.linalg.norm(b, axis=-1, keepdims=True)
    return b, r, np.ones((n_cases, n))


def first_order_sum_of_weights_angle(b, r, w):
    """Predicted tilt of lambda0 = sum w against the exact lambda: p(lambda) =
    M(lambda)^-1 Z gives dp/dlambda = -M^-1 p, so p0 - p* ~ -J M^-1 p* with J = sum w - lambda*
    (eq. 6.21); lambda* from numpy's eigensolver (independent of QUEST's Newton step)."""
    B = np.einsum("ck,cki,ckj->cij", w, b, r)
    S = B + B.transpose(0, 2, 1)
    sigma = np.trace(B, axis1=1, axis2=2)
    Z = np.stack([B[:, 1, 2] - B[:, 2, 1], B[:, 2, 0] - B[:, 0, 2], B[:, 0, 1] - B[:, 1, 0]], 1)
    K = np.zeros((len(B), 4, 4))
    K[:, :3, :3] = S - sigma[:, None, None] * np.eye(3)
    K[:, :3, 3] = K[:, 3, :3] = Z
    K[:, 3, 3] = sigma
    lam = np.linalg.eigvalsh(K)[:, -1]
    J = w.sum(1) - lam
    M = (lam + sigma)[:, None, None] * np.eye(3) - S
    p = np.linalg.solve(M, Z[..., None])[..., 0]
    dp = -J[:, None] * np.linalg.solve(M, p[..., None])[..., 0]

    def q_of(p):
        return np.concatenate([p, np.ones((len(p), 1))], 1) / np.sqrt(1 + np.sum(p * p, 1))[:, None]

    return angle_between(q_of(p + dp), q_of(p)), J


def test_sum_of_weights_eigenvalue_is_exact_without_noise():
    b, r, w = small_rotation_case(0.0)
    args = (jnp.asarray(b), jnp.asarray(r), jnp.asarray(w))
    q_exact, _ = quest(*args)
    q_thesis, valid = quest(*args, eigenvalue="sum-of-weights")
    assert bool(np.all(valid))
    assert angle_between(np.asarray(q_thesis), np.asarray(q_exact)).max() < 1e-9


@pytest.mark.parametrize("noise_rad", [1e-3, 1e-2])
def test_sum_of_weights_eigenvalue_tilts_by_the_first_order_amount(noise_rad):
    """With noise lambda0 = sum w is off by the loss J ~ noise^2, and the estimate moves by
    the first-order amount J |M^-1 p| (within 5 %), far below the estimation error itself
    for the thesis's sensor noise."""
    b, r, w = small_rotation_case(noise_rad)
    args = (jnp.asarray(b), jnp.asarray(r), jnp.asarray(w))
    q_exact = np.asarray(q_method(*args)[0])
    q_thesis = np.asarray(quest(*args, eigenvalue="sum-of-weights")[0])
    diff = angle_between(q_thesis, q_exact)
    predicted, J = first_order_sum_of_weights_angle(b, r, w)
    assert np.all(J > 0)
    np.testing.assert_allclose(diff, predicted, rtol=0.05, atol=1e-13)


def test_sum_of_weights_difference_is_second_order_in_the_noise():
    """Ten times the noise gives a hundred times the difference (J ~ noise^2): the median
    ratio lies within 100 +- 20 %."""
    diffs = []
    for noise in (1e-3, 1e-2):
        b, r, w = small_rotation_case(noise)
        args = (jnp.asarray(b), jnp.asarray(r), jnp.asarray(w))
        diffs.append(angle_between(np.asarray(quest(*args, eigenvalue="sum-of-weights")[0]),
                                   np.asarray(quest(*args)[0])))
    assert np.median(diffs[1] / diffs[0]) == pytest.approx(100, rel=0.2)


def test_unknown_eigenvalue_option_is_refused():
    b, r, w = small_rotation_case(0.0, n_cases=1)
    with pytest.raises(ValueError, match="eigenvalue"):
        quest(jnp.asarray(b), jnp.asarray(r), jnp.asarray(w), eigenvalue="exact")


def test_scenario_method_quest_sum_of_weights_reaches_the_solver():
    """fsw.determination.method = "quest-sum-of-weights" runs QUEST with lambda0 = sum w:
    the same attitude as calling quest(..., eigenvalue="sum-of-weights"), and with noisy
    vectors not the same as "quest"."""
    from adcskit.fsw.vector_determination import VectorDetermination

    b, r, _ = small_rotation_case(0.02, n_cases=1)
    refs = {"b_eci": jnp.asarray(r[0, 0]), "sun_eci": jnp.asarray(r[0, 1])}
    readings = {"b_meas": jnp.asarray(3e-5 * b[0, 0]), "sun_meas": jnp.asarray(b[0, 1]),
                "sun_valid": jnp.array(True)}
    w = jnp.array([0.8, 0.2, 0.0])

    def estimate(method, rd):
        return np.asarray(VectorDetermination(w, w, method).estimate(rd, refs)[0])

    exact, thesis = estimate("quest", readings), estimate("quest-sum-of-weights", readings)
    direct = np.asarray(attitude_matrix(quest(jnp.asarray(b[0]), jnp.asarray(r[0]), w[:2],
                                              eigenvalue="sum-of-weights")[0]))
    np.testing.assert_allclose(thesis, direct, atol=1e-12)
    assert np.abs(thesis - exact).max() > 1e-9
