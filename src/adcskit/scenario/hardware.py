"""Scenario tables for the spacecraft's geometry, sensors and actuators (SI unless the key
names its unit)."""

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from adcskit.scenario.common import FOV, NonNegative, PositiveFloat, Strict, Vector3


class OpticalCoefficients(Strict):
    rho_s: Annotated[float, Field(ge=0, le=1)] = 0.0
    rho_d: Annotated[float, Field(ge=0, le=1)] = 0.0
    rho_a: Annotated[float, Field(ge=0, le=1)] = 1.0
    drag_coefficient: NonNegative = 2.2

    @model_validator(mode="after")
    def _energy_balance(self):
        total = self.rho_s + self.rho_d + self.rho_a
        if abs(total - 1) > 1e-9:
            raise ValueError(
                f"rho_s + rho_d + rho_a = {total:.6g}; expected the optical coefficients to sum "
                "to 1 (Pareschi et al. 2024, §6.2)")
        return self


class Facet(OpticalCoefficients):
    area_m2: PositiveFloat
    normal: Vector3
    centre_m: Vector3

    @field_validator("normal")
    @classmethod
    def _nonzero(cls, v):
        if np.linalg.norm(v) < 1e-12:
            raise ValueError("zero vector; expected the facet's outward normal (body axes)")
        return v


class Geometry(Strict):
    preset: Literal["none", "cube", "microsat", "custom"] = Field(
        "none", description="cube: side cube_side_m; microsat: 70 cm cube + four 70x70 cm panels "
        "along y (Pareschi §3.1), stowed panels add no facets; custom: the facets list")
    cube_side_m: PositiveFloat = 0.1
    body: OpticalCoefficients = OpticalCoefficients()
    panels: OpticalCoefficients = OpticalCoefficients()
    facets: list[Facet] = []

    @model_validator(mode="after")
    def _custom(self):
        if self.preset == "custom" and not self.facets:
            raise ValueError("preset 'custom' needs a facets list")
        return self


class Magnetometer(Strict):
    rate_hz: PositiveFloat | None = Field(None, description="default: the flight-software rate")
    noise_density_nt_per_sqrt_hz: NonNegative | None = None
    noise_sigma_nt: NonNegative | None = None
    noise_peak_nt: NonNegative | None = None
    periodic_amplitude_nt: Vector3 = [0.0, 0.0, 0.0]
    periodic_period_s: PositiveFloat = 5920.8
    periodic_phase_deg: float = 0.0
    resolution_nt: NonNegative = 0.0
    bias_nt: Vector3 = [0.0, 0.0, 0.0]
    scale_factor: Vector3 = [0.0, 0.0, 0.0]
    misalignment_deg: Vector3 = [0.0, 0.0, 0.0]
    coil_coupling_t_per_am2: list[list[float]] = [[0.0] * 3] * 3

    @model_validator(mode="after")
    def _one_noise(self):
        given = [k for k in ("noise_density_nt_per_sqrt_hz", "noise_sigma_nt", "noise_peak_nt")
                 if getattr(self, k) is not None]
        if len(given) > 1:
            raise ValueError(f"{' and '.join(given)} both given; expected at most one noise form")
        return self


class SunSensors(Strict):
    layout: Literal["compass1", "custom"] = Field(
        "compass1", description="compass1: five heads on all faces but +b3 (nadir)")
    boresights: list[Vector3] = []
    fov_deg: FOV = 140.0
    accuracy_deg: NonNegative = 0.0
    rate_hz: PositiveFloat | None = None
    misalignment_deg: Vector3 = [0.0, 0.0, 0.0]

    @model_validator(mode="after")
    def _custom(self):
        if self.layout == "custom" and not self.boresights:
            raise ValueError("layout 'custom' needs boresights")
        return self


class HorizonSensor(Strict):
    boresight: Vector3 = [1.0, 0.0, 0.0]
    fov_deg: FOV = 33.0
    accuracy_deg: NonNegative = 1.0
    rate_hz: PositiveFloat = 30.0
    misalignment_deg: Vector3 = [0.0, 0.0, 0.0]


class Gyro(Strict):
    rate_hz: PositiveFloat | None = None
    arw_deg_per_sqrt_h: NonNegative = 0.0
    bias_instability_deg_per_h: NonNegative = 0.0
    bias_correlation_s: PositiveFloat = 3600.0
    initial_bias_deg_per_h: Vector3 = [0.0, 0.0, 0.0]
    misalignment_deg: Vector3 = [0.0, 0.0, 0.0]


class Sensors(Strict):
    magnetometer: Magnetometer = Magnetometer()
    sun: SunSensors | None = None
    horizon: HorizonSensor | None = None
    gyro: Gyro | None = None


class MagnetorquerHardware(Strict):
    max_dipole_am2: PositiveFloat = 0.052
    saturation: Literal["direction-preserving", "per-axis-clip"] = "direction-preserving"
    quantisation_am2: NonNegative = 0.0
    rate_limit_am2_s: NonNegative = Field(0.0, description="0: no rate limit")
    noise_am2: NonNegative = 0.0
    time_constant_s: NonNegative = Field(0.0, description="RL time constant L/R; 0: instantaneous")
    turns_area_m2: PositiveFloat = Field(2.082, description="N A of one coil (current = m / NA)")
    measurement_window_s: NonNegative = Field(
        0.0, description="time-division multiplexing: coils off for this long at the start of "
        "each flight-software period while the magnetometer samples (0: off)")


PerWheel = PositiveFloat | list[PositiveFloat]
PerWheelNonNegative = NonNegative | list[NonNegative]


class Wheels(Strict):
    """Reaction wheels: spin axes given (``layout = "custom"``) or from a layout; each
    per-wheel value is one number for all wheels or a list of one per wheel."""

    layout: Literal["custom", "orthogonal", "pyramid"] = Field(
        "custom", description="custom: the axes list; orthogonal: x, y, z; pyramid: four wheels "
        "about +z at azimuths 45, 135, 225, 315 deg, canted cant_deg from the x-y plane")
    cant_deg: Annotated[float, Field(gt=0, lt=90)] = Field(
        35.26438968275466, description="pyramid: elevation of each axis above the x-y plane "
        "(default asin(1/sqrt 3): equal torque capacity about x, y and z)")
    axes: list[Vector3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    rotor_inertia_kg_m2: PerWheel = 1.6e-3
    max_speed_rpm: PerWheel = 6000.0
    max_torque_nm: PerWheel = 0.1
    torque_rate_limit_nm_s: NonNegative = 0.0
    torque_noise_nm: NonNegative = 0.0
    speed_noise_rpm: NonNegative = 0.0
    coulomb_friction_nm: PerWheelNonNegative = Field(
        0.0, description="bearing friction -c sgn(Omega) on each rotor")
    viscous_friction_nm_s_per_rad: PerWheelNonNegative = Field(
        0.0, description="viscous friction -c_v Omega on each rotor")
    initial_speed_rpm: list[float] | None = None
    failed: list[Annotated[int, Field(ge=0)]] = Field(
        [], description="indices (from 0) of failed wheels: no motor torque, friction only; "
        "the flight software allocates to the others")

    @field_validator("axes")
    @classmethod
    def _unit(cls, v):
        if not v or any(np.linalg.norm(a) < 1e-12 for a in v):
            raise ValueError("expected one or more non-zero spin axes (body axes)")
        return v

    @model_validator(mode="after")
    def _layout(self):
        if self.layout != "custom":
            axes = layout_axes(self.layout, self.cant_deg)
            if "axes" in self.model_fields_set and not np.allclose(
                    np.asarray(self.axes) / np.linalg.norm(self.axes, axis=1, keepdims=True),
                    axes, atol=1e-12):
                raise ValueError(f"layout {self.layout!r} and a different axes list both given; "
                                 "expected one of them (layout = \"custom\" for axes)")
            self.axes = axes.tolist()
        n = len(self.axes)
        if any(i >= n for i in self.failed):
            raise ValueError(f"failed = {self.failed}: expected wheel indices 0 to {n - 1}")
        for key in ("rotor_inertia_kg_m2", "max_speed_rpm", "max_torque_nm",
                    "coulomb_friction_nm", "viscous_friction_nm_s_per_rad"):
            value = getattr(self, key)
            if isinstance(value, list) and len(value) != n:
                raise ValueError(f"{key} has {len(value)} values; expected one number or one "
                                 f"per wheel ({n})")
        return self


def layout_axes(layout: str, cant_deg: float) -> np.ndarray:
    """(W, 3) unit spin axes of a standard layout. The four-wheel pyramid about +z:
    a_i = (cos c cos az_i, cos c sin az_i, sin c), az_i = 45 + 90 i deg, so that
    sum a_i a_i^T = diag(2 cos^2 c, 2 cos^2 c, 4 sin^2 c), (4/3) I for sin c = 1/sqrt 3."""
    if layout == "orthogonal":
        return np.eye(3)
    c = np.radians(cant_deg)
    az = np.radians(45.0 + 90.0 * np.arange(4))
    return np.stack([np.cos(c) * np.cos(az), np.cos(c) * np.sin(az), np.full(4, np.sin(c))], 1)


class Actuators(Strict):
    magnetorquer: MagnetorquerHardware = MagnetorquerHardware()
    wheels: Wheels | None = None
