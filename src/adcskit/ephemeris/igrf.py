"""Geomagnetic field: IGRF-14 or IGRF-10 spherical harmonics, Gießelmann's (2006) dipole models.

IGRF: the potential
V = a sum_n (a/r)^(n+1) sum_m (g_n^m cos m phi + h_n^m sin m phi) P_n^m(cos theta)
with Schmidt semi-normalised P_n^m, and B = -grad V (Gießelmann 2006, eq. 3.11-3.13):

    B_r     =  sum (a/r)^(n+2) (n+1) sum (g cos m phi + h sin m phi) P_n^m
    B_theta = -sum (a/r)^(n+2)       sum (g cos m phi + h sin m phi) dP_n^m/dtheta
    B_phi   = -1/sin(theta) sum (a/r)^(n+2) sum m (-g sin m phi + h cos m phi) P_n^m

in geocentric spherical coordinates (r, colatitude theta, east longitude phi), a = 6371.2 km.
Coefficients come from the official IAGA file ``IGRF14.shc`` shipped with the package; they
are linear in time between the 5-year epochs (secular variation, eq. 3.12), valid 1900-2030.
``model="IGRF-10"`` takes the thesis's own coefficients (its Appendix D), valid 2005-2010.
"""

from functools import cache, wraps
from importlib import resources

import erfa
import numpy as np

from adcskit.constants import R_EARTH_IGRF
from adcskit.ephemeris.time import mjd_to_utc_text
from adcskit.field_models import IGRF10_YEARS, igrf14_rows, model_years

MAX_DEGREE = 13


class FieldModelError(ValueError):
    """A request outside what the field model covers."""


MODELS = ("IGRF-14", "IGRF-10")


@cache
def coefficients(model: str = "IGRF-14"):
    """(epoch_jd (T,), g (T, 14, 14), h (T, 14, 14)) in nT of a field model.

    IGRF-14: the official IAGA file ``IGRF14.shc`` (1900-2030, 5-year epochs). IGRF-10: the
    coefficients of Gießelmann (2006), Appendix D, in ``IGRF10.txt``: the 2005.0 main field
    and its secular variation, as the two epochs 2005.0 and 2010.0 = 2005.0 + 5 years of it
    (the model's validity, eq. 3.12)."""
    if model == "IGRF-10":
        return _igrf10()
    years = np.array(model_years(model))
    g = np.zeros((len(years), MAX_DEGREE + 1, MAX_DEGREE + 1))
    h = np.zeros_like(g)
    for row in igrf14_rows()[2:]:
        n, m = int(row[0]), int(row[1])
        vals = np.array([float(v) for v in row[2:]])
        if m >= 0:
            g[:, n, m] = vals
        else:
            h[:, n, -m] = vals
    return _epochs_jd(years), g, h


def _epochs_jd(years):
    return np.array([sum(erfa.cal2jd(int(y), 1, 1)) for y in years])


def _igrf10():
    text = resources.files("adcskit.ephemeris").joinpath("data/IGRF10.txt").read_text()
    g = np.zeros((2, MAX_DEGREE + 1, MAX_DEGREE + 1))
    h = np.zeros_like(g)
    for line in text.splitlines():
        if line.strip() and not line.startswith("#"):
            n, m, g0, h0, g_dot, h_dot = line.split()
            n, m = int(n), int(m)
            g[:, n, m] = float(g0), float(g0) + 5 * float(g_dot)
            h[:, n, m] = float(h0), float(h0) + 5 * float(h_dot)
    return _epochs_jd(IGRF10_YEARS), g, h


def coefficients_at(jd, model: str = "IGRF-14"):
    """g, h (N, 14, 14) [nT] at Julian dates, linear in time between epochs (eq. 3.12)."""
    epoch_jd, g, h = coefficients(model)
    jd = np.atleast_1d(np.asarray(jd, dtype=float))
    if np.any(jd < epoch_jd[0]) or np.any(jd > epoch_jd[-1]):
        first, last = (mjd_to_utc_text(x - 2400000.5) for x in (jd.min(), jd.max()))
        lo, hi = (mjd_to_utc_text(e - 2400000.5) for e in (epoch_jd[0], epoch_jd[-1]))
        raise FieldModelError(
            f"epoch_utc: the run's dates {first} to {last} UTC are outside {model} "
            f"({lo} to {hi} UTC); expected a run inside it"
        )
    k = np.clip(np.searchsorted(epoch_jd, jd, side="right") - 1, 0, len(epoch_jd) - 2)
    f = ((jd - epoch_jd[k]) / (epoch_jd[k + 1] - epoch_jd[k]))[:, None, None]
    return g[k] + f * (g[k + 1] - g[k]), h[k] + f * (h[k + 1] - h[k])


def schmidt_legendre(theta, nmax):
    """Schmidt semi-normalised P_n^m(cos theta) and dP_n^m/dtheta, each (nmax+1, nmax+1, N)."""
    c, s = np.cos(theta), np.sin(theta)
    P = np.zeros((nmax + 1, nmax + 1) + theta.shape)
    dP = np.zeros_like(P)
    P[0, 0] = 1.0
    if nmax >= 1:
        P[1, 0], dP[1, 0] = c, -s
        P[1, 1], dP[1, 1] = s, c
    for n in range(2, nmax + 1):
        k = np.sqrt((2 * n - 1) / (2 * n))
        P[n, n] = k * s * P[n - 1, n - 1]
        dP[n, n] = k * (c * P[n - 1, n - 1] + s * dP[n - 1, n - 1])
        for m in range(n):
            a = np.sqrt(n * n - m * m)
            b = np.sqrt((n - 1) ** 2 - m * m)
            P[n, m] = ((2 * n - 1) * c * P[n - 1, m] - b * P[n - 2, m]) / a
            dP[n, m] = ((2 * n - 1) * (c * dP[n - 1, m] - s * P[n - 1, m]) - b * dP[n - 2, m]) / a
    return P, dP


def igrf_spherical(r_m, theta, phi, jd, max_degree=MAX_DEGREE, model="IGRF-14"):
    """IGRF (B_r, B_theta, B_phi) [T] at geocentric radius [m], colatitude and longitude [rad]."""
    if not 1 <= int(max_degree) <= MAX_DEGREE:
        raise FieldModelError(f"max_degree = {max_degree}: expected an integer 1..{MAX_DEGREE}")
    nmax = int(max_degree)
    r_m, theta, phi, jd = np.broadcast_arrays(
        *(np.asarray(x, float) for x in (r_m, theta, phi, jd)))
    shape = r_m.shape
    r_m, theta, phi, jd = (x.ravel() for x in (r_m, theta, phi, jd))
    g, h = coefficients_at(jd, model)
    P, dP = schmidt_legendre(theta, nmax)
    ratio = R_EARTH_IGRF / r_m
    br, bt, bp = (np.zeros_like(r_m) for _ in range(3))
    cos_m = [np.cos(m * phi) for m in range(nmax + 1)]
    sin_m = [np.sin(m * phi) for m in range(nmax + 1)]
    for n in range(1, nmax + 1):
        rn = ratio ** (n + 2)
        for m in range(n + 1):
            gc = g[:, n, m] * cos_m[m] + h[:, n, m] * sin_m[m]
            br += rn * (n + 1) * gc * P[n, m]
            bt -= rn * gc * dP[n, m]
            bp -= rn * m * (-g[:, n, m] * sin_m[m] + h[:, n, m] * cos_m[m]) * P[n, m]
    bp /= np.where(np.abs(np.sin(theta)) < 1e-12, 1e-12, np.sin(theta))
    return tuple(1e-9 * x.reshape(shape) for x in (br, bt, bp))


def spherical_to_ecef(theta, phi, b_r, b_theta, b_phi):
    """Rotate (B_r, B_theta, B_phi) to ECEF Cartesian components."""
    st, ct, sp, cp = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
    return np.stack(
        [
            b_r * st * cp + b_theta * ct * cp - b_phi * sp,
            b_r * st * sp + b_theta * ct * sp + b_phi * cp,
            b_r * ct - b_theta * st,
        ],
        -1,
    )


#: points per evaluation: the (N, 14, 14) coefficient and Legendre arrays of a field model grow
#: with the number of points, so that a long run's ephemeris evaluates them in blocks
BLOCK_POINTS = 4096


def _in_blocks(field):
    """``field(r_ecef (N, 3), jd (N,), ...)`` evaluated BLOCK_POINTS points at a time: the same
    values (every point is independent), with temporaries bounded whatever N."""
    @wraps(field)
    def blocked(r_ecef, jd, *args):
        r_ecef = np.asarray(r_ecef, float)
        jd = np.broadcast_to(np.asarray(jd, float), r_ecef.shape[:1])
        if len(r_ecef) <= BLOCK_POINTS:
            return field(r_ecef, jd, *args)
        return np.concatenate([field(r_ecef[k:k + BLOCK_POINTS], jd[k:k + BLOCK_POINTS], *args)
                               for k in range(0, len(r_ecef), BLOCK_POINTS)])

    return blocked


@_in_blocks
def igrf_ecef(r_ecef, jd, max_degree=MAX_DEGREE, model="IGRF-14"):
    """IGRF field vector [T] in ECEF at ECEF positions [m] (N, 3)."""
    r = np.linalg.norm(r_ecef, axis=-1)
    theta = np.arccos(np.clip(r_ecef[..., 2] / r, -1.0, 1.0))
    phi = np.arctan2(r_ecef[..., 1], r_ecef[..., 0])
    return spherical_to_ecef(theta, phi, *igrf_spherical(r, theta, phi, jd, max_degree, model))


@_in_blocks
def centred_dipole_ecef(r_ecef, jd, model="IGRF-14"):
    """Tilted centred dipole from g_1^0, g_1^1, h_1^1 (the degree-1 IGRF, Gießelmann 2006,
    §3.3.3): B = (a/r)^3 [3 (m . r_hat) r_hat - m] with m = (g_1^1, h_1^1, g_1^0)."""
    g, h = coefficients_at(jd, model)
    m = 1e-9 * np.stack([g[:, 1, 1], h[:, 1, 1], g[:, 1, 0]], -1)
    r = np.linalg.norm(r_ecef, axis=-1, keepdims=True)
    rh = r_ecef / r
    return (R_EARTH_IGRF / r) ** 3 * (3 * np.sum(m * rh, -1, keepdims=True) * rh - m)


def dipole_parameters(jd, model="IGRF-14"):
    """B0 [T], dipole co-elevation theta_m and east longitude phi_m [rad] of the degree-1 field
    (Gießelmann 2006, eq. 3.16-3.18): B0 = sqrt(g10^2 + g11^2 + h11^2),
    theta_m = acos(g10 / B0), phi_m = atan2(h11, g11)."""
    g, h = coefficients_at(jd, model)
    g10, g11, h11 = g[:, 1, 0], g[:, 1, 1], h[:, 1, 1]
    b0 = np.sqrt(g10**2 + g11**2 + h11**2)
    return 1e-9 * b0, np.arccos(g10 / b0), np.arctan2(h11, g11)


def dipole_field_strength(r_m, magnetic_latitude, b0_t):
    """|B| = B0 (R_E / R)^3 sqrt(1 + 3 sin^2 lambda_m)  (Gießelmann 2006, eq. 3.6)."""
    return b0_t * (R_EARTH_IGRF / np.asarray(r_m)) ** 3 * np.sqrt(
        1 + 3 * np.sin(magnetic_latitude) ** 2
    )


def orbit_dipole_field(u, r_m, incl_mag, b0_t):
    """Periodic dipole field in the orbit frame (o1 along-track, o2 anti-orbit-normal, o3 nadir),
    for a circular orbit at argument of latitude u measured from the magnetic ascending node
    (Gießelmann 2006, eq. 5.24): B_o = M/R^3 [cos u sin i_m, -cos i_m, 2 sin u sin i_m]."""
    k = b0_t * (R_EARTH_IGRF / np.asarray(r_m)) ** 3
    return np.stack(
        [k * np.cos(u) * np.sin(incl_mag), -k * np.cos(incl_mag) * np.ones_like(u),
         2 * k * np.sin(u) * np.sin(incl_mag)], -1,
    )
