"""Euler-angle kinematics 312 and 313 with the singularity switcher (Pareschi et al. 2024, §5,
eq. 8-9).

Angles s = (phi, theta, psi). A_312 = R2(psi) R1(theta) R3(phi), A_313 = R3(psi) R1(theta) R3(phi)
with the frame rotations R_k. Their rates (eq. 8):

    312: phi'   = (w_z cos psi - w_x sin psi) / cos theta
         theta' =  w_x cos psi + w_z sin psi
         psi'   =  w_y - (w_z cos psi - w_x sin psi) tan theta
    313: phi'   = (w_x sin psi + w_y cos psi) / sin theta
         theta' =  w_x cos psi - w_y sin psi
         psi'   =  w_z - (w_x sin psi + w_y cos psi) cot theta

312 is singular at cos theta = 0, 313 at sin theta = 0. The switcher integrates one set; when
|cos theta_312| < tol (or |sin theta_313| < tol) it converts to the other set through the
attitude matrix (eq. 9) and continues there. Set 0 is 312, set 1 is 313.
"""

import jax.numpy as jnp

from adcskit._linalg import mm


def _r1(a):
    c, s, o, z = jnp.cos(a), jnp.sin(a), jnp.ones_like(a), jnp.zeros_like(a)
    return jnp.stack([jnp.stack([o, z, z], -1), jnp.stack([z, c, s], -1),
                      jnp.stack([z, -s, c], -1)], -2)


def _r2(a):
    c, s, o, z = jnp.cos(a), jnp.sin(a), jnp.ones_like(a), jnp.zeros_like(a)
    return jnp.stack([jnp.stack([c, z, -s], -1), jnp.stack([z, o, z], -1),
                      jnp.stack([s, z, c], -1)], -2)


def _r3(a):
    c, s, o, z = jnp.cos(a), jnp.sin(a), jnp.ones_like(a), jnp.zeros_like(a)
    return jnp.stack([jnp.stack([c, s, z], -1), jnp.stack([-s, c, z], -1),
                      jnp.stack([z, z, o], -1)], -2)


def matrix_312(s):
    return mm(mm(_r2(s[..., 2]), _r1(s[..., 1])), _r3(s[..., 0]))


def matrix_313(s):
    return mm(mm(_r3(s[..., 2]), _r1(s[..., 1])), _r3(s[..., 0]))


def angles_312(A):
    """Eq. 9: phi = atan2(-A21, A22), theta = asin(A23), psi = atan2(-A13, A33)."""
    return jnp.stack([jnp.arctan2(-A[..., 1, 0], A[..., 1, 1]),
                      jnp.arcsin(jnp.clip(A[..., 1, 2], -1, 1)),
                      jnp.arctan2(-A[..., 0, 2], A[..., 2, 2])], -1)


def angles_313(A):
    """Eq. 9: phi = atan2(A31, -A32), theta = acos(A33), psi = atan2(A13, A23)."""
    return jnp.stack([jnp.arctan2(A[..., 2, 0], -A[..., 2, 1]),
                      jnp.arccos(jnp.clip(A[..., 2, 2], -1, 1)),
                      jnp.arctan2(A[..., 0, 2], A[..., 1, 2])], -1)


def rates_312(s, w):
    _, th, ps = s[0], s[1], s[2]
    k = w[2] * jnp.cos(ps) - w[0] * jnp.sin(ps)
    return jnp.stack([k / jnp.cos(th), w[0] * jnp.cos(ps) + w[2] * jnp.sin(ps),
                      w[1] - k * jnp.tan(th)])


def rates_313(s, w):
    _, th, ps = s[0], s[1], s[2]
    k = w[0] * jnp.sin(ps) + w[1] * jnp.cos(ps)
    return jnp.stack([k / jnp.sin(th), w[0] * jnp.cos(ps) - w[1] * jnp.sin(ps),
                      w[2] - k * jnp.cos(th) / jnp.sin(th)])


def euler_matrix(s, euler_set):
    return jnp.where(euler_set == 0, matrix_312(s), matrix_313(s))


def euler_rates(s, w, euler_set):
    # each branch guarded so that the unused one cannot produce NaN at its own singularity
    s312 = jnp.where(euler_set == 0, s, jnp.array([0.0, 0.0, 0.0]))
    s313 = jnp.where(euler_set == 1, s, jnp.array([0.0, 1.0, 0.0]))
    return jnp.where(euler_set == 0, rates_312(s312, w), rates_313(s313, w))


def switch_if_needed(s, euler_set, tol):
    """Convert to the other set when the active one is within ``tol`` of its singularity."""
    A = euler_matrix(s, euler_set)
    near = jnp.where(euler_set == 0, jnp.abs(jnp.cos(s[1])) < tol, jnp.abs(jnp.sin(s[1])) < tol)
    new_set = jnp.where(near, 1 - euler_set, euler_set)
    converted = jnp.where(new_set == 0, angles_312(A), angles_313(A))
    return jnp.where(near, converted, s), new_set
