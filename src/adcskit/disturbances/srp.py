"""Solar-radiation-pressure torque on the facets, P = flux / c, zero in shadow (equations in
``adcskit.disturbances.facets``; Pareschi et al. 2024, eq. 12; Gießelmann 2006, eq. 3.5)."""

from typing import ClassVar

from adcskit._linalg import mv
from adcskit._pytree import pytree_dataclass, static
from adcskit.component import Disturbance, Signal
from adcskit.constants import SPEED_OF_LIGHT
from adcskit.disturbances.facets import Facets, facets_from_config, srp_force_torque


@pytree_dataclass
class SolarRadiationPressure(Disturbance):
    facets: Facets
    pressure_pa: float
    reflectance: float
    model: str = static("optical")

    name: ClassVar[str] = "srp"
    signals: ClassVar = (Signal("torque_srp", "N m", "solar-radiation-pressure torque, body axes",
                                ("axis",)),)
    ephemeris_needs: ClassVar = ("sun_eci", "illumination")

    @classmethod
    def from_config(cls, table, clock, scenario):
        """``[environment]``: ``solar_flux_w_m2`` -> P = flux / c, ``srp_model``,
        ``reflectance``; the facets of ``[spacecraft.geometry]``."""
        return cls(facets_from_config(scenario.spacecraft), table.solar_flux_w_m2 / SPEED_OF_LIGHT,
                   0.0 if table.reflectance is None else table.reflectance,  # optical: unread
                   table.srp_model)

    def torque(self, truth):
        _, torque = srp_force_torque(self.facets.configured(truth.deployed),
                                     mv(truth.A_bn, truth.env["sun_eci"]),
                                     truth.env["illumination"], self.pressure_pa, self.model,
                                     self.reflectance)
        return torque
