"""Atmospheric density and the co-rotating wind.

- ``exponential_density``: rho = rho0 exp(-(h - h0)/H) (Pareschi et al. 2024, eq. 14, with
  rho0 = 1.585e-12 kg/m^3, h0 = 450 km, H = 60.828 km).
- ``tabulated_exponential_density``: the same law by altitude band, from the table of the US
  Standard Atmosphere 1976 / CIRA-72 band constants (Vallado 2013, Table 8-4).
- ``msis_density``: NRLMSIS 2.1 through pymsis, F10.7, F10.7a and Ap passed explicitly so that
  pymsis never looks for (or downloads) index files.
- ``relative_wind``: v_rel = v - w_E x r (atmosphere co-rotating with the Earth).
"""

import erfa
import numpy as np

from adcskit.constants import OMEGA_EARTH

# h0 [km], rho0 [kg/m^3], H [km]   (Vallado 2013, Table 8-4)
EXPONENTIAL_BANDS = np.array(
    [
        (0, 1.225, 7.249), (25, 3.899e-2, 6.349), (30, 1.774e-2, 6.682),
        (40, 3.972e-3, 7.554), (50, 1.057e-3, 8.382), (60, 3.206e-4, 7.714),
        (70, 8.770e-5, 6.549), (80, 1.905e-5, 5.799), (90, 3.396e-6, 5.382),
        (100, 5.297e-7, 5.877), (110, 9.661e-8, 7.263), (120, 2.438e-8, 9.473),
        (130, 8.484e-9, 12.636), (140, 3.845e-9, 16.149), (150, 2.070e-9, 22.523),
        (180, 5.464e-10, 29.740), (200, 2.789e-10, 37.105), (250, 7.248e-11, 45.546),
        (300, 2.418e-11, 53.628), (350, 9.518e-12, 53.298), (400, 3.725e-12, 58.515),
        (450, 1.585e-12, 60.828), (500, 6.967e-13, 63.822), (600, 1.454e-13, 71.835),
        (700, 3.614e-14, 88.667), (800, 1.170e-14, 124.64), (900, 5.245e-15, 181.05),
        (1000, 3.019e-15, 268.00),
    ]
)


def geodetic(r_ecef):
    """Geodetic longitude, latitude [rad] and height [m] on WGS-84 (erfa.gc2gd)."""
    lon, lat, h = erfa.gc2gd(1, np.asarray(r_ecef, float))
    return lon, lat, h


def exponential_density(h_m, rho0=1.585e-12, h0_m=450e3, scale_height_m=60.828e3):
    """rho = rho0 exp(-(h - h0) / H)  (Pareschi et al. 2024, eq. 14)."""
    return rho0 * np.exp(-(np.asarray(h_m) - h0_m) / scale_height_m)


def tabulated_exponential_density(h_m):
    """Exponential law with the band constants of Vallado (2013) Table 8-4, h in 0..1000+ km."""
    h_km = np.asarray(h_m, float) / 1e3
    k = np.clip(np.searchsorted(EXPONENTIAL_BANDS[:, 0], h_km, side="right") - 1, 0, None)
    h0, rho0, H = EXPONENTIAL_BANDS[k].T
    return rho0 * np.exp(-(h_km - h0) / H)


def msis_density(dates_utc, lon, lat, h_m, f107, f107a, ap):
    """NRLMSIS 2.1 total mass density [kg/m^3] (pymsis); F10.7 [sfu], its 81-day mean and the
    daily Ap (used for all seven ap slots) are given explicitly."""
    import pymsis

    n = len(dates_utc)
    out = pymsis.calculate(
        np.asarray(dates_utc, dtype="datetime64[ns]"), np.degrees(lon), np.degrees(lat),
        np.asarray(h_m) / 1e3, f107s=np.full(n, f107), f107as=np.full(n, f107a),
        aps=np.full((n, 7), float(ap)),
        version=2.1,
    )
    return out[..., pymsis.Variable.MASS_DENSITY]


def relative_wind(r_eci, v_eci):
    """v_rel = v - w_E x r [m/s], the velocity relative to a co-rotating atmosphere."""
    return v_eci - np.cross([0.0, 0.0, OMEGA_EARTH], r_eci)
