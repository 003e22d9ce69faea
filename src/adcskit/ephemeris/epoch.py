"""Facts of a scenario at its epoch: the orbit's elements, size and inclination, its state at
epoch, the centred dipole's strength and the orbit plane's angle to the magnetic equator.

Gain synthesis and the build read them (default B-dot and LQR gains, the orbit-frame initial
attitude); the ephemeris table (``adcskit.ephemeris.table``) propagates the same truth orbit
(``truth_orbit``) over its grid. Each is computed from the scenario alone, without a table.
"""

import math

import numpy as np

from adcskit.constants import MU_EARTH
from adcskit.ephemeris import igrf, orbit
from adcskit.ephemeris.time import gcrs_to_itrs_matrix, parse_epoch, time_scales, utc_jd


def scenario_inclination_deg(scenario) -> float:
    """i [deg] of the orbit at epoch (the TLE's for SGP4)."""
    orb = scenario.orbit
    if orb.model == "sgp4":
        return float(np.degrees(orbit.parse_tle(orb.tle_line1, orb.tle_line2).inclo))
    return float(orb.inclination_deg)


def kepler_elements(orb) -> orbit.KeplerElements:
    """The osculating elements at epoch of a Kepler orbit (``scenario.orbit``) in SI units."""
    return orbit.KeplerElements(
        a=orb.semi_major_axis_km * 1e3, e=orb.eccentricity, i=np.radians(orb.inclination_deg),
        raan=np.radians(orb.raan_deg), argp=np.radians(orb.arg_perigee_deg),
        nu=np.radians(orb.true_anomaly_deg),
    )


def truth_orbit(orb, t, ts, R_ei):
    """(r, v) GCRS of the scenario's orbit at ``t`` seconds from epoch."""
    if orb.model == "sgp4":
        return orbit.sgp4_orbit(orb.tle_line1, orb.tle_line2, ts, R_ei)
    return orbit.kepler_orbit(kepler_elements(orb), t, j2=orb.model == "kepler-j2")


_EPOCH_STATES: dict = {}


def epoch_position_velocity(scenario):
    """(r, v) GCRS at epoch, computed once per orbit and epoch (campaign runs share them)."""
    key = (scenario.epoch_utc, scenario.orbit.model_dump_json())
    if key not in _EPOCH_STATES:
        t = np.array([0.0])
        ts = time_scales(parse_epoch(scenario.epoch_utc), t)
        r, v = truth_orbit(scenario.orbit, t, ts, gcrs_to_itrs_matrix(ts))
        _EPOCH_STATES[key] = (r[0], v[0])
    return _EPOCH_STATES[key]


def magnetic_equator_inclination(scenario) -> float:
    """xi [rad]: angle between the orbit plane and the magnetic equator at epoch (the orbit
    normal against the IGRF dipole axis)."""
    r, v = epoch_position_velocity(scenario)
    ts = time_scales(parse_epoch(scenario.epoch_utc), np.array([0.0]))
    _, theta, phi = igrf.dipole_parameters(ts.jd_utc[0] + ts.jd_utc[1])
    axis_ecef = np.array([np.sin(theta[0]) * np.cos(phi[0]), np.sin(theta[0]) * np.sin(phi[0]),
                          np.cos(theta[0])])
    axis = gcrs_to_itrs_matrix(ts)[0].T @ axis_ecef
    h = np.cross(r, v)
    return float(np.arccos(abs(h @ axis) / np.linalg.norm(h)))


def dipole_b0_t(sc) -> float:
    """B0 [T] of the IGRF centred dipole at the scenario's epoch."""
    return float(igrf.dipole_parameters(sum(utc_jd(parse_epoch(sc.epoch_utc))))[0][0])


def semi_major_axis_m(sc) -> float:
    """a [m] from the orbital period (the TLE's mean motion for SGP4)."""
    return (MU_EARTH * (sc.orbit.period_s / (2 * math.pi)) ** 2) ** (1 / 3)


def perigee_radius_m(sc) -> float:
    """r_p = a (1 - e) [m]."""
    orb = sc.orbit
    e = (orbit.parse_tle(orb.tle_line1, orb.tle_line2).ecco if orb.model == "sgp4"
         else orb.eccentricity)
    return semi_major_axis_m(sc) * (1 - e)
