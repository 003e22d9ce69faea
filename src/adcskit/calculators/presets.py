"""Spacecraft-and-orbit presets for the design tools, and their derivation from scenarios.

``compass1``: Gießelmann (2006) Table 7.1 with the worst-case assumptions of §3.2 and §7.2.2
(|w| = 0.328 rad/s, B_max = 4.65e-5 T at 600 km, m_max = 0.052 A m^2); the IGRF-10 dipole of
§3.3.3 (B0 = 30036.74 nT, magnetic-equator inclination 10.26 deg, so i_m = 98.18 - 10.26).
``microsat``: Pareschi et al. (2024) deployed (eq. 1), nadir attitude x_b to nadir and z_b
along the orbit normal: roll (along-track) y_b, pitch z_b, yaw x_b. ``microsat-stowed``: eq. 2.
Any scenario preset or file is accepted too: its inertia in body axes taken as roll, pitch,
yaw, its orbit's semi-major axis and inclination, the IGRF dipole at its epoch (B0, the orbit's
inclination xi to the magnetic equator, the polar field at perigee as B_max), its initial rate
(at least 2 n) as the B-dot design rate, its geometry, CG offset, residual dipole and sensors.
"""

import math
from dataclasses import dataclass

from adcskit.constants import MU_EARTH


@dataclass(frozen=True)
class DesignCase:
    name: str
    inertia_body: tuple  # (I_xx, I_yy, I_zz) body axes
    roll_pitch_yaw_axes: tuple  # body axis indices along o1, o2, o3
    semi_major_axis_m: float
    inclination_deg: float
    m_max_am2: float | None = 0.052  # None: a scenario that gives no coil limit
    w_max_rad_s: float = 0.328
    b_max_t: float = 4.65e-5
    b0_t: float = 30036.74e-9
    magnetic_equator_inclination_deg: float = 10.26
    xi_deg: float | None = None  # orbit vs magnetic equator for k_w (None: i_m)
    epoch_utc: str = "2005-11-14T04:09:31.75Z"
    # for the disturbance budget and the sun coverage (None: the document's assumptions)
    box_sides_m: tuple | None = None
    residual_dipole_am2: float | None = None
    cp_cg_offset_m: float | None = None
    sun_fov_half_deg: float | None = None
    turns_area_m2: float | None = None

    @property
    def altitude_km(self):
        return (self.semi_major_axis_m - 6378.137e3) / 1e3

    @property
    def mean_motion(self):
        return math.sqrt(MU_EARTH / self.semi_major_axis_m**3)

    @property
    def orbit_inertia(self):
        """(I_roll, I_pitch, I_yaw)."""
        return tuple(self.inertia_body[k] for k in self.roll_pitch_yaw_axes)

    @property
    def incl_mag_rad(self):
        return math.radians(self.inclination_deg - self.magnetic_equator_inclination_deg)


PRESETS = {
    "compass1": DesignCase("compass1", (1.98e-3, 2.10e-3, 1.88e-3), (0, 1, 2), 7070.8e3, 98.182,
                           box_sides_m=(0.1, 0.1, 0.1), turns_area_m2=2.082),
    "microsat": DesignCase("microsat", (22.9724, 7.7770, 23.1895), (1, 2, 0), 6851e3, 97.40,
                           m_max_am2=15.0, xi_deg=84.58, epoch_utc="2023-12-16T12:00:00Z"),
    "microsat-stowed": DesignCase("microsat-stowed", (8.1667, 8.1667, 8.1667), (1, 2, 0),
                                  6851e3, 97.40, m_max_am2=15.0, xi_deg=84.58,
                                  epoch_utc="2023-12-16T12:00:00Z"),
}


def design_case(preset=None, file=None) -> DesignCase:
    """A design case from a design preset, a scenario preset name or a scenario TOML file."""
    from adcskit.scenario import ScenarioError, load_scenario, preset_names

    if preset in PRESETS:
        return PRESETS[preset]
    source = file or preset
    if source is None:
        raise ScenarioError("design: give --preset NAME or --file SCENARIO.toml")
    if preset is not None and preset not in preset_names():
        raise ScenarioError(f"--preset {preset!r}: unknown; expected one of: "
                            + ", ".join(list(PRESETS) + preset_names()))
    sc = load_scenario(source)
    import numpy as np

    from adcskit.ephemeris.epoch import (
        dipole_b0_t,
        magnetic_equator_inclination,
        perigee_radius_m,
        scenario_inclination_deg,
        semi_major_axis_m,
    )
    from adcskit.synthesis.default_gains import polar_field_t

    a, b0 = semi_major_axis_m(sc), dipole_b0_t(sc)
    geometry, mtq = sc.spacecraft.geometry, sc.actuators.magnetorquer
    sides = {"cube": (geometry.cube_side_m,) * 3, "box": tuple(geometry.box_sides_m or ()),
             "microsat": (0.7, 0.7, 0.7)}.get(geometry.preset)
    xi_deg, incl_deg = math.degrees(magnetic_equator_inclination(sc)), scenario_inclination_deg(sc)
    return DesignCase(
        sc.name, tuple(np.diag(sc.inertia)), (0, 1, 2), a, incl_deg,
        m_max_am2=None if mtq.max_dipole_am2 is None else float(np.min(mtq.max_dipole_am2)),
        # the design rate and field of adcskit.synthesis.default_gains.bdot_gain
        w_max_rad_s=max(float(np.linalg.norm(sc.initial.w_bn_body_rad_s)),
                        2 * math.sqrt(MU_EARTH / a**3)),
        b_max_t=polar_field_t(b0, perigee_radius_m(sc)), b0_t=b0,
        magnetic_equator_inclination_deg=incl_deg - xi_deg,  # so that i_m = xi
        xi_deg=xi_deg, epoch_utc=sc.epoch_utc, box_sides_m=sides,
        residual_dipole_am2=float(np.linalg.norm(sc.spacecraft.residual_dipole_am2)) or None,
        cp_cg_offset_m=float(np.linalg.norm(sc.spacecraft.cg_m)) or None,
        sun_fov_half_deg=sc.sensors.sun.fov_deg / 2 if sc.sensors.sun else None,
        turns_area_m2=mtq.turns_area_m2)
