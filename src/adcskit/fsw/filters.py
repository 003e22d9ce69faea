"""Discrete filters and differentiators for the flight software.

- ``butterworth(order, cutoff_rad_s, sample_time_s)``: low-pass Butterworth designed by the
  bilinear transform with pre-warping at the cut-off (s = 2/Ts (z-1)/(z+1), the analogue
  cut-off w_a = 2/Ts tan(w_c Ts / 2)), so that |H| = 1/sqrt(2) (-3.01 dB) exactly at w_c.
  Runs in transposed direct form II on any trailing shape (vectors, 3x3 matrices).
  Pareschi et al. (2024) use 2nd order at 0.5 rad/s on the attitude matrix, 1st order at
  1 rad/s before the rate, 1st order at 0.06 rad/s after the dB/dt derivative.
- ``orthonormalise(A)``: the nearest rotation matrix (polar decomposition U V^T), for filtered
  attitude matrices.
- ``rate_from_attitude_matrices``: Pareschi et al. (2024) eq. 39, A' = -[w x] A, with a
  backward difference: [w x] ~ -(A_k - A_{k-1}) A_k^T / Ts (skew part).
- ``rate_from_quaternions``: w = 2 Xi(q)^T q' with Xi(q) = [q4 I + [q x]; -q^T] (inverse of
  Gießelmann 2006, eq. 2.14), q' by backward difference (Gießelmann 2006, §6.4).
- ``StateVariableFilter``: the B-dot differentiator of Gießelmann (2006) eq. 5.10-5.13.
"""

import jax.numpy as jnp
import numpy as np

from adcskit._linalg import vee
from adcskit._pytree import pytree_dataclass
from adcskit.dynamics.quaternion import cross_matrix
from adcskit.fsw.bdot import StateVariableFilter

__all__ = ["Butterworth", "butterworth", "orthonormalise", "rate_from_attitude_matrices",
           "rate_from_quaternions", "StateVariableFilter"]


@pytree_dataclass
class Butterworth:
    """y = H(z) x with H = b(z^-1) / a(z^-1), a[0] = 1."""

    b: jnp.ndarray  # (order + 1,)
    a: jnp.ndarray  # (order + 1,)
    zi: jnp.ndarray  # (order,) state at rest on a unit input (scipy.signal.lfilter_zi)

    @property
    def order(self):
        return self.b.shape[0] - 1

    def init(self, x0):
        """State at rest on the constant input x0 (no start-up transient)."""
        x0 = jnp.asarray(x0, float)
        return self.zi.reshape((-1,) + (1,) * x0.ndim) * x0

    def step(self, z, x):
        """(state, output) for one sample x (transposed direct form II)."""
        y = self.b[0] * x + z[0]
        n = self.order
        parts = [z[i + 1] + self.b[i + 1] * x - self.a[i + 1] * y for i in range(n - 1)]
        parts.append(self.b[n] * x - self.a[n] * y)
        return jnp.stack(parts), y


def butterworth(order: int, cutoff_rad_s: float, sample_time_s: float) -> Butterworth:
    nyquist = np.pi / sample_time_s
    if not 0 < cutoff_rad_s < nyquist:
        raise ValueError(f"cutoff_rad_s = {cutoff_rad_s}: expected 0 < w_c < pi/Ts = {nyquist:.4g}")
    from scipy import signal  # here: importing scipy.signal costs 0.3 s

    b, a = signal.butter(int(order), cutoff_rad_s / (2 * np.pi), btype="low",
                         fs=1.0 / sample_time_s)
    return Butterworth(jnp.asarray(b), jnp.asarray(a), jnp.asarray(signal.lfilter_zi(b, a)))


def orthonormalise(A):
    """Nearest rotation matrix (Frobenius norm): U diag(1, 1, det(U V^T)) V^T."""
    U, _, Vt = jnp.linalg.svd(A)
    d = jnp.linalg.det(U @ Vt)
    D = jnp.stack([jnp.ones_like(d), jnp.ones_like(d), d], -1)
    return jnp.einsum("...ij,...j,...jk->...ik", U, D, Vt)


def rate_from_attitude_matrices(A_prev, A, sample_time_s):
    """w_bn_body from two attitude matrices Ts apart (Pareschi et al. 2024, eq. 39)."""
    W = -(A - A_prev) @ jnp.swapaxes(A, -1, -2) / sample_time_s
    return vee(0.5 * (W - jnp.swapaxes(W, -1, -2)))


def rate_from_quaternions(q_prev, q, sample_time_s):
    """w = 2 Xi(q)^T (q - q_prev) / Ts, q_prev sign-aligned with q."""
    q_prev = q_prev * jnp.where(jnp.sum(q * q_prev, -1, keepdims=True) < 0, -1.0, 1.0)
    q_dot = (q - q_prev) / sample_time_s
    qv, q4 = q[..., :3], q[..., 3:]
    xi_top = q4[..., None] * jnp.eye(3) + cross_matrix(qv)  # (3, 3)
    return 2.0 * (jnp.einsum("...ji,...j->...i", xi_top, q_dot[..., :3]) - qv * q_dot[..., 3:])
