"""Residual magnetic dipole torque T = D x B (Gießelmann 2006, eq. 3.7; Pareschi et al. 2024,
eq. 10), D the spacecraft's parasitic dipole [A m^2] in body axes."""

from typing import ClassVar

import jax.numpy as jnp

from adcskit._linalg import mv
from adcskit._pytree import pytree_dataclass
from adcskit.component import Disturbance, Signal


def residual_dipole_torque(dipole_body_am2, b_body):
    return jnp.cross(dipole_body_am2, b_body)


@pytree_dataclass
class ResidualDipole(Disturbance):
    dipole_body_am2: jnp.ndarray  # (3,)

    name: ClassVar[str] = "magnetic"
    signals: ClassVar = (Signal("torque_magnetic", "N m",
                                "residual-dipole torque D x B, body axes", ("axis",)),)
    ephemeris_needs: ClassVar = ("b_eci",)

    @classmethod
    def from_config(cls, table, clock, scenario):
        """``spacecraft.residual_dipole_am2`` (enabled by ``environment.residual_dipole``)."""
        return cls(jnp.asarray(scenario.spacecraft.residual_dipole_am2))

    def torque(self, truth):
        return residual_dipole_torque(self.dipole_body_am2, mv(truth.A_bn, truth.env["b_eci"]))
