"""Control laws and actuator allocation (JAX, batched over leading dimensions).

- B-dot, normalised (Avanzini & Giulietti; Pareschi et al. 2024, eq. 33-36):
  D = -(k_w / |B|) d(B/|B|)/dt, with k_w = 2 n (1 + sin xi) I_min.
  (The other published form, m = C dB/dt, is ``adcskit.fsw.bdot``.)
- Nonlinear PD tracking of a target frame L (Pareschi et al. 2024, eq. 37-40):
  eps = (A_BL^T - A_BL)^V, w_BL = w - A_BL w_LN_L, M = -k1 eps - k2 w_BL.
- Magnetic LQR (Gießelmann 2006, eq. 5.14, 5.20): x = (dq_bo, dq_bo'), u = -K x,
  m = u x B with B in tesla, less the known parasitic dipole (§7.3.7). The published gains
  are ``K_LQR_COMPASS1`` (eq. 7.8) and ``K_LQR_REDUCED_YAW`` (eq. 7.9). Eq. 5.20 prints
  m = u x B / |B|, but the gains were synthesised with the control input matrix of eq. 5.23
  and 5.42, whose entries are products of field components in tesla (M^2 / R^6): that model
  is m = u x B. Measured here: with m = u x B the published K stabilises Compass-1 to
  sub-degree in two orbits and the closed loop's Floquet multipliers are 0.067 at most
  (published 0.0684); with the /|B| form the same K asks for ~10 A m^2, saturates the
  0.052 A m^2 coils and the attitude never settles.
- Allocation to three magnetorquers plus x and y wheels (Pareschi et al. 2024, eq. 45-48):
  the x wheel when |B_x| >= 1e-5 T, else the y wheel; the 3x3 solve gives
  cmd = [D_x, D_y, D_z, -h'_x, -h'_y] (with the wheel column corrected, see the function).
  Magnetorquers alone: m = B x tau / |B|^2, the part of tau perpendicular to B.
"""

import jax.numpy as jnp
import numpy as np

from adcskit._linalg import vee

K_LQR_COMPASS1 = np.array([
    [-9.0154, 0.0, 8.9811, -10889.0, 0.0, 5817.2],
    [0.0, -13.595, 0.0, 0.0, -9713.1, 0.0],
    [-9.0466, 0.0, -9.8674, 1534.7, 0.0, -15067.0],
])
"""Gießelmann (2006) eq. 7.8 (q = 20000): columns dq1..3, dq1'..3'."""

K_LQR_REDUCED_YAW = np.array([
    [-13.0, 0.0, 0.0, -11000.0, 0.0, 5820.0],
    [0.0, -22.0, 0.0, 0.0, -9720.0, 0.0],
    [0.0, 0.0, -6.0, 1535.0, 0.0, -15070.0],
])
"""Gießelmann (2006) eq. 7.9, reduced yaw feedback."""


def normalised_bdot_dipole(b_hat_dot, b_norm, k_w):
    """D = -(k_w / |B|) d(B/|B|)/dt  (Pareschi et al. 2024, eq. 33)."""
    return -k_w / jnp.where(b_norm > 0, b_norm, 1.0)[..., None] * b_hat_dot


def pd_tracking_torque(A_bl, w_bn_body, w_ln_l, k1, k2):
    """M = -k1 (A_BL^T - A_BL)^V - k2 (w - A_BL w_LN)  (Pareschi et al. 2024, eq. 37-40)."""
    eps = vee(jnp.swapaxes(A_bl, -1, -2) - A_bl)
    w_bl = w_bn_body - jnp.einsum("...ij,...j->...i", A_bl, w_ln_l)
    return -k1 * eps - k2 * w_bl, eps, w_bl


def lqr_dipole(K, q_bo, q_bo_dot, b_body, parasitic_dipole=0.0, normalise=False):
    """m = u x B with u = -K (dq, dq'), minus the known parasitic dipole; with
    ``normalise`` m = u x B / |B| as eq. 5.20 prints it."""
    x = jnp.concatenate([q_bo[..., :3], q_bo_dot[..., :3]], -1)
    u = -jnp.einsum("...ij,...j->...i", K, x)
    m = jnp.cross(u, b_body)
    if normalise:
        b_norm = jnp.linalg.norm(b_body, axis=-1, keepdims=True)
        m = m / jnp.where(b_norm > 0, b_norm, 1.0)
    return m - parasitic_dipole


def allocate_magnetorquers(torque, b_body):
    """m = B x tau / |B|^2: its torque m x B is the part of tau perpendicular to B."""
    b2 = jnp.sum(b_body**2, -1, keepdims=True)
    return jnp.cross(b_body, torque) / jnp.where(b2 > 0, b2, 1.0)


def allocate_magnetorquers_and_wheels(torque, b_body, threshold_t=1e-5):
    """(dipole (3,), wheel momentum rates h' of the x and y wheels (2,)) by the logic of
    Pareschi et al. (2024) eq. 45-48: the x wheel when |B_x| >= 1e-5 T, else the y wheel, never
    both; the other two unknowns are dipoles, found by one 3x3 solve of M = D x B - h'.

    With the x wheel the unknowns are (-h'_x, D_y, D_z) and the matrix has columns
    e_x, (B_z, 0, -B_x), (-B_y, B_x, 0); with the y wheel (D_x, -h'_y, D_z) and columns
    (0, -B_z, B_y), e_y, (-B_y, B_x, 0). Its determinant is B_x^2 (resp. -B_y^2), singular when
    B_x = 0 (resp. B_y = 0), as the document says. The document prints the wheel's column as
    (1, -B_z, B_y) (resp. (B_z, 1, -B_x)), the wheel's unit vector plus the absent dipole's
    column: a command solved with that matrix does not produce M once that dipole is set to
    zero, so adcskit uses the wheel's unit vector alone.
    """
    bx, by, bz = b_body[..., 0], b_body[..., 1], b_body[..., 2]
    z, o = jnp.zeros_like(bx), jnp.ones_like(bx)
    use_x = (jnp.abs(bx) >= threshold_t)[..., None]
    col_dx = jnp.stack([z, -bz, by], -1)
    col_dy = jnp.stack([bz, z, -bx], -1)
    col_dz = jnp.stack([-by, bx, z], -1)
    ex, ey = jnp.stack([o, z, z], -1), jnp.stack([z, o, z], -1)
    c0 = jnp.where(use_x, ex, col_dx)
    c1 = jnp.where(use_x, col_dy, ey)
    M = jnp.stack([c0, c1, col_dz], -1)
    sol = jnp.linalg.solve(M, torque[..., None])[..., 0]
    ux = use_x[..., 0]
    dipole = jnp.stack([jnp.where(ux, 0.0, sol[..., 0]), jnp.where(ux, sol[..., 1], 0.0),
                        sol[..., 2]], -1)
    h_dot = jnp.stack([jnp.where(ux, -sol[..., 0], 0.0), jnp.where(ux, 0.0, -sol[..., 1])], -1)
    return dipole, h_dot
