"""Attitude determination from vector observations (Wahba's problem).

All solvers take body-frame measurements ``b`` (..., N, 3), reference vectors ``r`` (..., N, 3)
(unit vectors; inertial or orbit frame) and weights ``w`` (..., N), and return
``(q, valid)``: the scalar-last quaternion of the attitude matrix A with b ~ A r (DESIGN
convention, q4 >= 0) and a validity flag. They minimise

    J(A) = 1/2 sum_k w_k |b_k - A r_k|^2        (Gießelmann 2006, eq. 6.3; Pareschi eq. 18)

through the attitude profile matrix B = sum_k w_k b_k r_k^T (eq. 6.16.b; Pareschi eq. 20).
Degenerate geometry (fewer than two non-parallel weighted vectors, zero weights) gives
valid = False and the identity quaternion; never NaN.
"""

import jax
import jax.numpy as jnp
import numpy as np

from adcskit.dynamics.quaternion import quaternion_from_matrix
from adcskit.geometry import triad_frame

_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
DEGENERACY_TOL = 1e-9


def _profile(b, r, w):
    return jnp.einsum("...k,...ki,...kj->...ij", w, b, r)


def _degenerate(B, w):
    """Rank < 2 of B (parallel or single vectors) or no positive weight."""
    s = jnp.linalg.svd(B, compute_uv=False)
    total = jnp.sum(jnp.where(w > 0, w, 0.0), -1)
    return (total <= 0) | (s[..., 1] <= DEGENERACY_TOL * jnp.where(total > 0, total, 1.0))


def _finish(q, bad):
    q = q * jnp.where(q[..., 3:] < 0, -1.0, 1.0)
    return jnp.where(bad[..., None], _IDENTITY, q), ~bad


def svd_method(b, r, w):
    """A = U diag(1, 1, det U det V) V^T with B = U S V^T (Markley 1988; Pareschi et al. 2024,
    eq. 21-27)."""
    B = _profile(b, r, w)
    bad = _degenerate(B, w)
    U, _, Vt = jnp.linalg.svd(B)
    d = jnp.linalg.det(U) * jnp.linalg.det(Vt)
    D = jnp.stack([jnp.ones_like(d), jnp.ones_like(d), d], -1)
    A = jnp.einsum("...ij,...j,...jk->...ik", U, D, Vt)
    return _finish(quaternion_from_matrix(A), bad)


def davenport_matrix(B):
    """K = [[S - sigma I, Z], [Z^T, sigma]] with S = B + B^T, sigma = tr B,
    Z = (B23 - B32, B31 - B13, B12 - B21)  (Gießelmann 2006, eq. 6.16)."""
    S = B + jnp.swapaxes(B, -1, -2)
    sigma = jnp.trace(B, axis1=-2, axis2=-1)
    Z = jnp.stack([B[..., 1, 2] - B[..., 2, 1], B[..., 2, 0] - B[..., 0, 2],
                   B[..., 0, 1] - B[..., 1, 0]], -1)
    top = jnp.concatenate([S - sigma[..., None, None] * jnp.eye(3), Z[..., :, None]], -1)
    bottom = jnp.concatenate([Z, sigma[..., None]], -1)[..., None, :]
    return jnp.concatenate([top, bottom], -2), S, sigma, Z


def q_method(b, r, w):
    """Davenport's q-method: q is the eigenvector of K for its largest eigenvalue (eq. 6.18)."""
    B = _profile(b, r, w)
    bad = _degenerate(B, w)
    K, *_ = davenport_matrix(B)
    _, vecs = jnp.linalg.eigh(K)
    return _finish(vecs[..., :, -1], bad)


QUEST_EIGENVALUES = ("newton", "sum-of-weights")


def _quest_lambda(S, sigma, Z, w, iterations=6):
    """Largest eigenvalue of K by Newton's method on Shuster's characteristic equation
    lambda^4 - (a + b) lambda^2 - c lambda + (a b + c sigma - d) = 0, from lambda0 = sum w
    (eq. 6.22), with a = sigma^2 - kappa, b = sigma^2 + Z.Z, c = det S + Z.S.Z,
    d = Z.S^2.Z, kappa = trace(adj S). ``iterations = 0`` returns lambda0 itself."""
    detS = jnp.linalg.det(S)
    kappa = 0.5 * (jnp.trace(S, axis1=-2, axis2=-1) ** 2 - jnp.trace(S @ S, axis1=-2, axis2=-1))
    a = sigma**2 - kappa
    bb = sigma**2 + jnp.sum(Z * Z, -1)
    SZ = jnp.einsum("...ij,...j->...i", S, Z)
    c = detS + jnp.sum(Z * SZ, -1)
    d = jnp.sum(SZ * SZ, -1)
    lam = jnp.sum(w, -1)
    for _ in range(iterations):
        f = lam**4 - (a + bb) * lam**2 - c * lam + (a * bb + c * sigma - d)
        df = 4 * lam**3 - 2 * (a + bb) * lam - c
        lam = lam - f / jnp.where(df != 0, df, 1.0)
    return lam


def quest(b, r, w, eigenvalue="newton"):
    """QUEST (Shuster 1981; Gießelmann 2006, eq. 6.8-6.25): Rodrigues parameters
    p = ((lambda + sigma) I - S)^-1 Z (eq. 6.24) and q = (p, 1) / sqrt(1 + p.p) (eq. 6.25).

    ``eigenvalue``: ``"newton"`` refines the largest eigenvalue of K by Newton's method (exact
    to round-off); ``"sum-of-weights"`` is the thesis's simplification lambda_opt = sum w - J
    ~ sum w (eq. 6.21-6.22), exact only when the loss J is zero (noise-free, consistent
    vectors) and otherwise off by J, which tilts q by an amount of order J (second order in
    the measurement noise). The Rodrigues parameters are singular for a 180 deg rotation: the
    method of sequential rotations solves the problem also with the references turned 180 deg
    about x, y and z and keeps the best-conditioned answer, rotated back."""
    if eigenvalue not in QUEST_EIGENVALUES:
        raise ValueError(f"eigenvalue = {eigenvalue!r}: expected one of {QUEST_EIGENVALUES}")
    iterations = 6 if eigenvalue == "newton" else 0
    B0 = _profile(b, r, w)
    bad = _degenerate(B0, w)
    flips = jnp.array([[1.0, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]])  # I, Rx, Ry, Rz (pi)
    # quaternions of those 180 deg frame rotations, scalar last
    flip_q = jnp.array([[0.0, 0, 0, 1], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]])

    def solve(flip):
        B = B0 * flip[..., None, :]  # r' = R r with R = diag(flip): B' = B R^T
        _, S, sigma, Z = davenport_matrix(B)
        lam = _quest_lambda(S, sigma, Z, w, iterations)
        M = (lam + sigma)[..., None, None] * jnp.eye(3) - S
        det = jnp.linalg.det(M)
        adjZ = jnp.einsum("...ij,...j->...i", _adjugate(M), Z)
        q = jnp.concatenate([adjZ, det[..., None]], -1)  # (adj(M) Z, det M) ~ (p, 1)
        norm = jnp.linalg.norm(q, axis=-1)
        return q / jnp.where(norm > 0, norm, 1.0)[..., None], jnp.abs(det) / jnp.where(
            norm > 0, norm, 1.0)

    qs, cond = jax.vmap(solve, out_axes=(-2, -1))(flips)
    best = jnp.argmax(cond, -1)
    q_flipped = jnp.take_along_axis(qs, best[..., None, None], -2)[..., 0, :]
    from adcskit.dynamics.quaternion import quaternion_multiply

    q = quaternion_multiply(q_flipped, jnp.take(flip_q, best, axis=0))
    return _finish(q, bad)


def _adjugate(M):
    """Adjugate of 3x3 matrices (rows of cofactors transposed)."""
    c0 = jnp.cross(M[..., 1, :], M[..., 2, :])
    c1 = jnp.cross(M[..., 2, :], M[..., 0, :])
    c2 = jnp.cross(M[..., 0, :], M[..., 1, :])
    return jnp.stack([c0, c1, c2], -1)


def triad(b, r):
    """TRIAD (Gießelmann 2006, §6.2): frames t1 = v1, t2 = v1 x v2 / |v1 x v2|, t3 = t1 x t2 built
    from the first two observations in body and reference axes (``geometry.triad_frame``);
    A = [t_b][t_r]^T. The first pair is trusted exactly."""
    def frame(v):  # and |t1 x v2|, 0 for parallel observations
        T = triad_frame(v[..., 0, :], v[..., 1, :])
        return T, jnp.linalg.norm(jnp.cross(T[..., 0], v[..., 1, :]), axis=-1)

    Tb, nb = frame(b)
    Tr, nr = frame(r)
    bad = (nb <= DEGENERACY_TOL) | (nr <= DEGENERACY_TOL)
    A = Tb @ jnp.swapaxes(Tr, -1, -2)
    return _finish(quaternion_from_matrix(A), bad)
