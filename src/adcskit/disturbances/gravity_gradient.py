"""Gravity-gradient torque.

    T_gg = 3 mu / |r|^5  r_b x (I r_b)

with r_b the position from the Earth's centre in body axes. For a circular orbit
mu / |r|^3 = w0^2 and r_b / |r| = -o3, which is Gießelmann (2006) eq. 2.30:
T_gg = 3 w0^2 (o3 x I o3).
"""

from typing import ClassVar

import jax.numpy as jnp

from adcskit._linalg import mv
from adcskit._pytree import pytree_dataclass
from adcskit.component import Disturbance, Signal
from adcskit.constants import MU_EARTH


def gravity_gradient_torque(inertia, r_body, mu=MU_EARTH):
    r2 = jnp.sum(r_body**2)
    return 3.0 * mu / (r2 * r2 * jnp.sqrt(r2)) * jnp.cross(r_body, mv(inertia, r_body))


@pytree_dataclass
class GravityGradient(Disturbance):
    """The gravity-gradient torque on the current configuration's inertia."""

    name: ClassVar[str] = "gravity_gradient"
    signals: ClassVar = (Signal("torque_gravity_gradient", "N m",
                                "gravity-gradient torque, body axes"),)
    ephemeris_needs: ClassVar = ("r_eci",)

    @classmethod
    def from_config(cls, table, clock, scenario):
        return cls()

    def torque(self, truth):
        return gravity_gradient_torque(truth.inertia, mv(truth.A_bn, truth.env["r_eci"]))
