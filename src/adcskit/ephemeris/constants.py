"""Physical constants (SI)."""

MU_EARTH = 3.986004418e14  # m^3/s^2, WGS-84 / EGM2008
R_EARTH_EQUATORIAL = 6378.137e3  # m, WGS-84
R_EARTH_IGRF = 6371.2e3  # m, IGRF reference radius
J2_EARTH = 1.08262668e-3  # EGM2008 (zero tide)
OMEGA_EARTH = 7.292115e-5  # rad/s, Earth rotation rate (IERS conventions)
R_SUN = 696.0e6  # m, solar radius
AU = 149_597_870_700.0  # m
SECONDS_PER_DAY = 86400.0
