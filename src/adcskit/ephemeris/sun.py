"""Sun direction and Earth shadow.

Sun: geocentric direction from the erfa planetary ephemeris (``epv00``, VSOP2000-based, good to
a few km for the Earth), corrected for annual aberration (``erfa.ab``): the apparent GCRS
direction that a sensor sees.

Shadow models return an illumination fraction nu in [0, 1]:
- cylindrical (Gießelmann 2006, eq. 6.33-6.34): shadow when u_sh . r_hat > 0 and
  |r| |u_sh x r_hat| <= R_E with u_sh = -s_hat; no penumbra.
- conical (Montenbruck & Gill 2000, §3.4.2): apparent radii a = asin(R_sun/|s - r|),
  b = asin(R_E/|r|) and their separation c; umbra for c < b - a, penumbra partial overlap.
"""

import erfa
import numpy as np

from adcskit.constants import AU, R_EARTH_EQUATORIAL, R_SUN, SECONDS_PER_DAY, SPEED_OF_LIGHT
from adcskit.ephemeris.time import TimeScales
from adcskit.geometry import in_cylindrical_shadow


def sun_position_gcrs(ts: TimeScales) -> np.ndarray:
    """Apparent geocentric Sun position [m] (N, 3), GCRS axes (TDB ~ TT)."""
    pvh, pvb = erfa.epv00(*ts.jd_tt)
    earth_helio = pvh["p"]  # AU
    dist = np.linalg.norm(earth_helio, axis=-1)
    u = -earth_helio / dist[..., None]
    v_earth = pvb["v"] * AU / SECONDS_PER_DAY / SPEED_OF_LIGHT
    bm1 = np.sqrt(1 - np.sum(v_earth**2, -1))
    u_app = erfa.ab(u, v_earth, dist, bm1)
    return u_app * (dist * AU)[..., None]


def sun_direction_gcrs(ts: TimeScales) -> np.ndarray:
    """Unit vector Earth -> Sun in GCRS (N, 3)."""
    s = sun_position_gcrs(ts)
    return s / np.linalg.norm(s, axis=-1, keepdims=True)


def cylindrical_illumination(r_eci, sun_hat, r_earth=R_EARTH_EQUATORIAL):
    """Illumination 0 in the shadow cylinder, else 1 (Gießelmann 2006, eq. 6.33-6.34; the
    test itself is ``adcskit.geometry.in_cylindrical_shadow``)."""
    shadow = in_cylindrical_shadow(np.asarray(r_eci, float), np.asarray(sun_hat, float), r_earth)
    return np.where(np.asarray(shadow), 0.0, 1.0)


def conical_illumination(r_eci, sun_pos_eci, r_earth=R_EARTH_EQUATORIAL):
    """Visible fraction of the solar disc, with umbra and penumbra (Montenbruck & Gill 2000,
    eq. 3.85-3.87)."""
    d = sun_pos_eci - r_eci
    rn, dn = np.linalg.norm(r_eci, axis=-1), np.linalg.norm(d, axis=-1)
    a = np.arcsin(R_SUN / dn)
    b = np.arcsin(r_earth / rn)
    c = np.arccos(np.clip(-np.sum(r_eci * d, -1) / (rn * dn), -1.0, 1.0))
    x = np.clip((c**2 + a**2 - b**2) / (2 * c), -a, a)
    y = np.sqrt(np.maximum(a**2 - x**2, 0.0))
    area = a**2 * np.arccos(np.clip(x / a, -1, 1)) + b**2 * np.arccos(
        np.clip((c - x) / b, -1, 1)
    ) - c * y
    nu = 1.0 - area / (np.pi * a**2)
    nu = np.where(c >= a + b, 1.0, nu)
    nu = np.where(c < b - a, 0.0, nu)
    return np.clip(nu, 0.0, 1.0)
