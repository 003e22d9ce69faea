"""Physical constants (SI), one name per concept, for every stage of adcskit, and the unit
conversions of scenario keys that are not SI."""

import math

MU_EARTH = 3.986004418e14  # m^3/s^2, WGS-84 / EGM2008
R_EARTH_EQUATORIAL = 6378.137e3  # m, WGS-84
R_EARTH_WGS72 = 6378.135e3  # m, WGS-72 (the radius of Gießelmann 2006's design equations)
R_EARTH_IGRF = 6371.2e3  # m, IGRF reference radius
J2_EARTH = 1.08262668e-3  # EGM2008 (zero tide)
OMEGA_EARTH = 7.292115e-5  # rad/s, Earth rotation rate (IERS conventions)
R_SUN = 696.0e6  # m, solar radius
AU = 149_597_870_700.0  # m
SECONDS_PER_DAY = 86400.0
SPEED_OF_LIGHT = 299_792_458.0  # m/s

# scenario units -> SI
T_PER_NT = 1e-9
RAD_S_PER_RPM = 2 * math.pi / 60
RAD_S_PER_DEG_H = math.radians(1.0) / 3600.0
RAD_PER_ARCSEC = math.radians(1.0) / 3600.0


def rad_per_sqrt_s(deg_per_sqrt_h: float) -> float:
    """An angle random walk in deg/sqrt(h) as rad/sqrt(s) (sqrt(1 h) = 60 sqrt(s))."""
    return math.radians(deg_per_sqrt_h) / 60.0


def rad_per_s_sqrt_s(deg_per_h_per_sqrt_h: float) -> float:
    """A rate random walk in deg/h/sqrt(h) as rad/s^1.5 (1 h^1.5 = 216000 s^1.5)."""
    return math.radians(deg_per_h_per_sqrt_h) / 216000.0
