"""Aerodynamic torque on the facets (equations in ``adcskit.disturbances.facets``; Pareschi
et al. 2024, eq. 13; Gießelmann 2006, eq. 3.3), with the density and the wind relative to the
co-rotating atmosphere from the ephemeris stage."""

from typing import ClassVar

from adcskit._linalg import mv
from adcskit._pytree import pytree_dataclass
from adcskit.component import Disturbance, Signal
from adcskit.disturbances.facets import Facets, drag_force_torque, facets_from_config


@pytree_dataclass
class AerodynamicDrag(Disturbance):
    facets: Facets

    name: ClassVar[str] = "drag"
    signals: ClassVar = (Signal("torque_drag", "N m", "aerodynamic torque, body axes", ("axis",)),)
    ephemeris_needs: ClassVar = ("v_rel_eci", "density")

    @classmethod
    def from_config(cls, table, clock, scenario):
        """Enabled by ``environment.drag``; the facets of ``[spacecraft.geometry]``."""
        return cls(facets_from_config(scenario.spacecraft))

    def torque(self, truth):
        _, torque = drag_force_torque(self.facets.configured(truth.deployed),
                                      mv(truth.A_bn, truth.env["v_rel_eci"]), truth.w_bn_body,
                                      truth.env["density"])
        return torque
