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


def gravity_gradient_torque(inertia, r_body, mu=MU_EARTH, r2=None):
    """T_gg of the body-axes position ``r_body``; ``r2`` = |r|^2 when it is known from the
    inertial position (a rotation keeps it: the loop passes it so that the runs of a batch,
    which share the orbit, share it too)."""
    r2 = jnp.sum(r_body**2) if r2 is None else r2
    return 3.0 * mu / (r2 * r2 * jnp.sqrt(r2)) * jnp.cross(r_body, mv(inertia, r_body))


@pytree_dataclass
class GravityGradient(Disturbance):
    """The gravity-gradient torque on the current configuration's inertia."""

    name: ClassVar[str] = "gravity_gradient"
    signals: ClassVar = (Signal("torque_gravity_gradient", "N m",
                                "gravity-gradient torque, body axes", ("axis",)),)
    ephemeris_needs: ClassVar = ("r_eci",)

    @classmethod
    def from_config(cls, table, clock, scenario):
        return cls()

    def torque(self, truth):
        r = truth.env["r_eci"]
        return gravity_gradient_torque(truth.inertia, mv(truth.A_bn, r), r2=jnp.sum(r**2))
