"""Attitude conventions, written once.

Quaternions are scalar-last, ``q = [q1, q2, q3, q4]`` with ``q4 = cos(phi/2)``, and describe
the attitude matrix ``A_BN`` that maps inertial components to body components
(Markley & Crassidis 2014; Gießelmann 2006, eq. 2.9-2.11):

    A(q) = (q4^2 - |q_v|^2) I + 2 q_v q_v^T - 2 q4 [q_v x]

with the cross-product matrix ``[a x] b = a x b`` (Gießelmann 2006, eq. 2.12). The kinematics
(Gießelmann 2006, eq. 2.14-2.15) are ``q' = 1/2 Omega(w) q`` with ``w = w_bn_body``. Every
function accepts leading batch dimensions. ``cross_matrix`` and ``attitude_matrix`` of a single
vector that is not a JAX array (a constant of the model as it is built) compute in NumPy, with
XLA's bits: an eager JAX operation compiles a kernel the first time a process meets its shape,
~40 ms each. (Arrays of thousands of rows would not keep the bits, XLA's kernels for them
round differently in the last place; nor would division and norms.)
"""

import jax.numpy as jnp
import numpy as np

from adcskit._linalg import mm, mv


def _xp(a):
    """NumPy for a single vector that is not a JAX array, else jax.numpy (in the loop: a
    tracer)."""
    return np if isinstance(a, np.ndarray) and a.ndim == 1 else jnp


def cross_matrix(a):
    """[a x], so that ``cross_matrix(a) @ b == cross(a, b)`` (Gießelmann 2006, eq. 2.12)."""
    xp = _xp(a)
    a1, a2, a3 = a[..., 0], a[..., 1], a[..., 2]
    z = xp.zeros_like(a1)
    return xp.stack(
        [
            xp.stack([z, -a3, a2], -1),
            xp.stack([a3, z, -a1], -1),
            xp.stack([-a2, a1, z], -1),
        ],
        -2,
    )


def attitude_matrix(q):
    """A_BN(q) = (q4^2 - |q_v|^2) I + 2 q_v q_v^T - 2 q4 [q_v x]  (Gießelmann 2006, eq. 2.11)."""
    xp = _xp(q)
    qv, q4 = q[..., :3], q[..., 3]
    eye = xp.eye(3, dtype=q.dtype)
    return (
        (q4**2 - xp.sum(qv**2, -1))[..., None, None] * eye
        + 2.0 * qv[..., :, None] * qv[..., None, :]
        - 2.0 * q4[..., None, None] * cross_matrix(qv)
    )


def omega_matrix(w):
    """Omega(w) of q' = 1/2 Omega(w) q for scalar-last q (Gießelmann 2006, eq. 2.15)."""
    w1, w2, w3 = w[..., 0], w[..., 1], w[..., 2]
    z = jnp.zeros_like(w1)
    return jnp.stack(
        [
            jnp.stack([z, w3, -w2, w1], -1),
            jnp.stack([-w3, z, w1, w2], -1),
            jnp.stack([w2, -w1, z, w3], -1),
            jnp.stack([-w1, -w2, -w3, z], -1),
        ],
        -2,
    )


def quaternion_derivative(q, w_body):
    """q' = 1/2 Omega(w) q  (Gießelmann 2006, eq. 2.14)."""
    return 0.5 * mv(omega_matrix(w_body), q)


def quaternion_multiply(p, q):
    """Composition in the A(q) convention: A(p ⊗ q) = A(p) A(q)."""
    pv, p4 = p[..., :3], p[..., 3]
    qv, q4 = q[..., :3], q[..., 3]
    vec = p4[..., None] * qv + q4[..., None] * pv - jnp.cross(pv, qv)
    return jnp.concatenate([vec, (p4 * q4 - jnp.sum(pv * qv, -1))[..., None]], -1)


def quaternion_conjugate(q):
    return jnp.concatenate([-q[..., :3], q[..., 3:]], -1)


def quaternion_from_axis_angle(axis, angle_rad):
    """q = [a sin(phi/2), cos(phi/2)] (Gießelmann 2006, eq. 2.9); A(q) rotates frames by phi."""
    axis = jnp.asarray(axis, dtype=float)
    axis = axis / jnp.linalg.norm(axis, axis=-1, keepdims=True)
    half = 0.5 * jnp.asarray(angle_rad, dtype=float)
    return jnp.concatenate([axis * jnp.sin(half)[..., None], jnp.cos(half)[..., None]], -1)


def quaternion_from_matrix(A):
    """Scalar-last quaternion of an attitude matrix (Shepperd's method), with q4 >= 0. A
    numpy array gives a numpy quaternion, computed on the host (a scenario's fixed mounting
    when a model is built: no JAX dispatch, which compiles each operation once a process)."""
    xp = np if isinstance(A, np.ndarray) else jnp
    A = xp.asarray(A)
    tr = xp.trace(A, axis1=-2, axis2=-1)
    d = xp.stack([A[..., 0, 0], A[..., 1, 1], A[..., 2, 2], tr], -1)
    # Four candidate (unnormalised) quaternions, each well conditioned when its pivot is largest.
    c0 = xp.stack(
        [1 + 2 * A[..., 0, 0] - tr, A[..., 0, 1] + A[..., 1, 0], A[..., 0, 2] + A[..., 2, 0],
         A[..., 1, 2] - A[..., 2, 1]], -1)
    c1 = xp.stack(
        [A[..., 1, 0] + A[..., 0, 1], 1 + 2 * A[..., 1, 1] - tr, A[..., 1, 2] + A[..., 2, 1],
         A[..., 2, 0] - A[..., 0, 2]], -1)
    c2 = xp.stack(
        [A[..., 2, 0] + A[..., 0, 2], A[..., 2, 1] + A[..., 1, 2], 1 + 2 * A[..., 2, 2] - tr,
         A[..., 0, 1] - A[..., 1, 0]], -1)
    c3 = xp.stack(
        [A[..., 1, 2] - A[..., 2, 1], A[..., 2, 0] - A[..., 0, 2], A[..., 0, 1] - A[..., 1, 0],
         1 + tr], -1)
    cands = xp.stack([c0, c1, c2, c3], -2)
    idx = xp.argmax(d, -1)
    q = xp.take_along_axis(cands, idx[..., None, None], -2)[..., 0, :]
    q = q / xp.linalg.norm(q, axis=-1, keepdims=True)
    return q * xp.where(q[..., 3:] < 0, -1.0, 1.0)


def error_angle_deg(A_bn, A_rn):
    """The three-axis error [deg] of the attitude A_BN against the reference A_RN (one sample,
    in the loop): the angle of the rotation A_BR = A_BN A_RN^T, 2 atan2(|q_e,1:3|, |q_e,4|)
    with q_e its quaternion (exact at all angles, unlike 2 acos q_e4 near zero)."""
    q_e = quaternion_from_matrix(mm(A_bn, A_rn.T))
    return jnp.degrees(2 * jnp.arctan2(jnp.linalg.norm(q_e[:3]), jnp.abs(q_e[3])))


def normalize(q):
    return q / jnp.linalg.norm(q, axis=-1, keepdims=True)
