"""Magnetorquers: saturation and the magnetic torque T = m x B.

Direction-preserving saturation (Gießelmann 2006, eq. 7.6): beta = max_i |m_i| / m_max and
m = m_req / beta when beta > 1, so that the torque keeps its direction. Per-axis clipping is
offered beside it (it changes the direction of the command when one axis saturates).
"""

import jax.numpy as jnp

from adcskit._pytree import pytree_dataclass, static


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
    """Three orthogonal coils along the body axes with a per-axis maximum dipole [A m^2]."""

    max_dipole_am2: jnp.ndarray
    saturation: str = static("direction-preserving")

    def command(self, m_req):
        if self.saturation == "direction-preserving":
            return saturate_direction_preserving(m_req, self.max_dipole_am2)
        return saturate_per_axis(m_req, self.max_dipole_am2)
