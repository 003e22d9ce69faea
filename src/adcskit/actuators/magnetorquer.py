"""Magnetorquers: saturation, quantisation, rate limit, RL lag, noise, current and charge.

Command chain (at each flight-software command):
    m = quantise(limit_rate(saturate(m_req)), q) + noise
- direction-preserving saturation (Gießelmann 2006, eq. 7.6): beta = max_i |m_i| / m_max and
  m = m_req / beta when beta > 1, so that the torque keeps its direction; per-axis clipping is
  offered beside it (it turns the command when one axis saturates);
- quantisation to the driver resolution (16-bit DAC: I_max N A / (2^16 - 1) = 7.943e-7 A m^2,
  Gießelmann 2006 §7.2.4);
- rate limiter [A m^2/s] and white noise (Pareschi et al. 2024, §9.1).
Between commands the produced dipole follows the command as a first-order RL circuit,
m' = (m_cmd - m) / tau with tau = L / R(T) (Gießelmann 2006, eq. 4.31-4.32, Table 4.5), solved
exactly over each integration step. The coil current is |m_i| / (N A) and the charge drawn is
its time integral summed over the coils (eq. 7.5). Torque T = m x B (eq. 5.3).
"""

import jax
import jax.numpy as jnp

from adcskit._pytree import pytree_dataclass, static
from adcskit.sensors.noise import quantise


def saturate_direction_preserving(m_req, m_max):
    beta = jnp.max(jnp.abs(m_req) / m_max)
    safe_beta = jnp.where(beta > 1.0, beta, 1.0)  # guarded: no division by zero in either branch
    return m_req / safe_beta


def saturate_per_axis(m_req, m_max):
    return jnp.clip(m_req, -m_max, m_max)


def magnetic_torque(m_body, b_body):
    """T = m x B  (Gießelmann 2006, eq. 5.3)."""
    return jnp.cross(m_body, b_body)


@pytree_dataclass
class Magnetorquers:
    """Three orthogonal coils along the body axes."""

    max_dipole_am2: jnp.ndarray  # (3,)
    quantisation_am2: float = 0.0
    rate_limit_am2_s: float = 0.0  # 0: none
    noise_am2: float = 0.0
    time_constant_s: float = 0.0  # 0: instantaneous
    turns_area_m2: float = 1.0  # N A of one coil, for the current
    saturation: str = static("direction-preserving")
    noisy: bool = static(False)
    lagged: bool = static(False)

    def command(self, m_req, key=None, previous=None, dt=0.0):
        if self.saturation == "direction-preserving":
            m = saturate_direction_preserving(m_req, self.max_dipole_am2)
        else:
            m = saturate_per_axis(m_req, self.max_dipole_am2)
        if previous is not None:
            step = self.rate_limit_am2_s * dt
            m = jnp.where(self.rate_limit_am2_s > 0,
                          previous + jnp.clip(m - previous, -step, step), m)
        m = quantise(m, self.quantisation_am2)
        if self.noisy and key is not None:
            m = m + self.noise_am2 * jax.random.normal(key, (3,))
        return m

    def respond(self, m_actual, m_cmd, dt):
        """(dipole at the end of dt, mean dipole over dt) of the exact first-order response."""
        if not self.lagged:
            return m_cmd, m_cmd
        tau = self.time_constant_s
        decay = jnp.exp(-dt / tau)
        mean = m_cmd + (m_actual - m_cmd) * (tau / dt) * (1 - decay)
        return m_cmd + (m_actual - m_cmd) * decay, mean

    def current_a(self, m_actual):
        return jnp.abs(m_actual) / self.turns_area_m2
