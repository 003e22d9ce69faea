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
    rrw_deg_per_h_per_sqrt_h: NonNegative = Field(
        0.0, description="rate random walk (bias drift) sigma_u; with it the noise follows "
        "the discrete Farrenkopf model")
    scale_factor: Vector3 = Field([0.0, 0.0, 0.0], description="per-axis scale-factor error")
    quantisation_deg_s: NonNegative = Field(0.0, description="output resolution; 0: none")
    range_deg_s: PositiveFloat | None = Field(None, description="output clipped to +-range")


class StarTracker(Strict):
    """Star tracker: body quaternion with datasheet noise, exclusions and latency."""

    rate_hz: PositiveFloat | None = Field(None, description="default: the flight-software rate")
    boresight: Vector3 = [0.0, 0.0, 1.0]
    cross_boresight_sigma_arcsec: NonNegative = 10.0
    about_boresight_sigma_arcsec: NonNegative = 70.0
    misalignment_deg: Vector3 = [0.0, 0.0, 0.0]
    sun_exclusion_deg: Annotated[float, Field(ge=0, le=180)] = 45.0
    earth_exclusion_deg: Annotated[float, Field(ge=0, le=180)] = Field(
        20.0, description="from the Earth's limb")
    max_rate_deg_s: PositiveFloat = 1.0
    latency_samples: Annotated[int, Field(ge=0, le=100)] = 0

    @field_validator("boresight")
    @classmethod
    def _nonzero(cls, v):
        if np.linalg.norm(v) < 1e-12:
            raise ValueError("zero vector; expected the boresight direction (body axes)")
        return v


class Sensors(Strict):
    magnetometer: Magnetometer = Magnetometer()
    sun: SunSensors | None = None
    horizon: HorizonSensor | None = None
    gyro: Gyro | None = None
    star_tracker: StarTracker | None = None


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


class Wheels(Strict):
    axes: list[Vector3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    rotor_inertia_kg_m2: PositiveFloat = 1.6e-3
    max_speed_rpm: PositiveFloat = 6000.0
    max_torque_nm: PositiveFloat = 0.1
    torque_rate_limit_nm_s: NonNegative = 0.0
    torque_noise_nm: NonNegative = 0.0
    speed_noise_rpm: NonNegative = 0.0
    initial_speed_rpm: list[float] | None = None

    @field_validator("axes")
    @classmethod
    def _unit(cls, v):
        if not v or any(np.linalg.norm(a) < 1e-12 for a in v):
            raise ValueError("expected one or more non-zero spin axes (body axes)")
        return v


class Actuators(Strict):
    magnetorquer: MagnetorquerHardware = MagnetorquerHardware()
    wheels: Wheels | None = None
