"""On-board reference models: what the flight computer knows, not the truth
(Gießelmann 2006, §6.3). JAX, batched over leading dimensions; the field map is built once,
on the ground, with numpy. The ephemeris stage evaluates them along the on-board orbit
(``adcskit.ephemeris.table.build_onboard``); ``adcskit.fsw`` exports them as part of the
flight-software library. The orbit frame and the shadow test they share with the truth models
are in ``adcskit.geometry``.

- ``low_precision_sun(jd)``: eq. 6.27-6.32 (mean anomaly, ecliptic longitude, obliquity;
  the Sun line of date, the spacecraft's parallax neglected, eq. 6.26).
- ``gmst(jd_ut1)``: eq. 6.44-6.45 [rad]; ``gast(jd_ut1)``: eq. 6.46-6.48.
- ``ecef_from_eci(gmst)``: eq. 6.43, a rotation about z.
- ``FieldMap``: IGRF unit vectors in ECEF on a latitude/longitude grid at one radius and date,
  stored as int16 (unit vector * 10^4, error <= 5e-5 per component: about 0.005 deg, eq.
  6.36-6.38), latitudes limited to +-(90 - |90 - i|) deg (eq. 6.35), bilinear interpolation;
  its nodes the IGRF's unit vectors there (the thesis's map) or fitted so that the lookup is
  closest to the IGRF over the cells (``least_squares_nodes``); optionally with its own error
  per cell (``cell_error_covariance``), computed on the ground with the map and stored beside
  it.
"""

import dataclasses

import jax.numpy as jnp
import numpy as np

from adcskit._pytree import pytree_dataclass, static
from adcskit.ephemeris.igrf import igrf_ecef

J2000 = 2451545.0


def low_precision_sun(jd, constants: str = "thesis"):
    """Unit vector Earth -> Sun of date (Gießelmann 2006, eq. 6.27-6.32).

    ``constants="thesis"`` uses the printed constants: M = 357.5277233 + 0.9856474 t,
    lambda = 282.94 + M. Measured against the apparent Sun of date (erfa) it is good to 0.013
    deg over 2005-2006 but drifts (0.027 deg in 2024), because 0.9856474 deg/day is the rate of
    the Sun's mean longitude, not of its mean anomaly (0.9856003 deg/day), and 282.94 + 357.5277
    = 280.4677 deg is 0.008 deg off the mean longitude at J2000. ``constants="almanac"`` uses
    the Astronomical Almanac's low-precision values (L = 280.460 + 0.9856474 t,
    g = 357.528 + 0.9856003 t), good to 0.01 deg over 1950-2050."""
    t = jnp.asarray(jd) - J2000
    if constants == "thesis":
        M = jnp.radians(357.5277233 + 0.9856474 * t)
        lam = jnp.radians(282.94) + M
    else:
        M = jnp.radians(357.528 + 0.9856003 * t)
        lam = jnp.radians(280.460 + 0.9856474 * t)
    lam_ecl = lam + jnp.radians(1.9146666471) * jnp.sin(M) + jnp.radians(0.02) * jnp.sin(2 * M)
    eps = jnp.radians(23.439291 - 3.5603559e-7 * t)
    return jnp.stack([jnp.cos(lam_ecl), jnp.sin(lam_ecl) * jnp.cos(eps),
                      jnp.sin(lam_ecl) * jnp.sin(eps)], -1)


def gmst(jd_ut1):
    """GMST [rad] by eq. 6.44: 6.697374558 h + 0.06570982441908 D0 + 1.00273790935 H
    + 0.000026 T^2, with D0 the days from J2000 to the previous midnight, H the UT hours of day
    and T the Julian centuries from J2000."""
    jd = jnp.asarray(jd_ut1)
    jd0 = jnp.floor(jd - 0.5) + 0.5  # previous midnight
    hours = (jd - jd0) * 24.0
    T = (jd - J2000) / 36525.0
    g = 6.697374558 + 0.06570982441908 * (jd0 - J2000) + 1.00273790935 * hours + 0.000026 * T**2
    return jnp.mod(g, 24.0) * (jnp.pi / 12.0)


def gast(jd_ut1):
    """GAST = GMST + dpsi cos(eps) with dpsi [h] = -0.000319 sin(Omega_moon) - 0.000024
    sin(2 lambda) (Gießelmann 2006, eq. 6.46-6.48)."""
    t = jnp.asarray(jd_ut1) - J2000
    omega_moon = jnp.radians(125.04 - 0.052954 * t)
    lam = jnp.radians(282.94 + 357.5277233 + 0.9856474 * t)
    eps = jnp.radians(23.439291 - 3.5603559e-7 * t)
    dpsi_h = -0.000319 * jnp.sin(omega_moon) - 0.000024 * jnp.sin(2 * lam)
    return gmst(jd_ut1) + dpsi_h * jnp.cos(eps) * (jnp.pi / 12.0)


def ecef_from_eci(theta):
    """A_ECEF,ECI: rotation about z by the sidereal angle (eq. 6.43)."""
    c, s = jnp.cos(theta), jnp.sin(theta)
    z, o = jnp.zeros_like(c), jnp.ones_like(c)
    return jnp.stack([jnp.stack([c, s, z], -1), jnp.stack([-s, c, z], -1),
                      jnp.stack([z, z, o], -1)], -2)


@pytree_dataclass
class FieldMap:
    """int16 unit field vectors (ECEF) on a regular latitude/longitude grid."""

    data: jnp.ndarray  # (n_lat, n_lon + 1, 3) int16, the last column repeats the first
    lat0_deg: float
    step_deg: float = static(0.5)
    scale: float = static(10_000.0)
    #: (n_lat - 1, n_lon, 3, 3) ECEF [rad^2]: each cell's mean(e e^T) of the lookup's error
    #: against the full model (``cell_error_covariance``), or None
    error_covariance: jnp.ndarray | None = None

    def _cell(self, r_ecef):
        """(i, j, fx, fy): the cell of each position and where in it (fractions 0..1)."""
        r = jnp.asarray(r_ecef)
        lat = jnp.degrees(jnp.arcsin(r[..., 2] / jnp.linalg.norm(r, axis=-1)))
        lon = jnp.mod(jnp.degrees(jnp.arctan2(r[..., 1], r[..., 0])), 360.0)
        n_lat, n_lon1 = self.data.shape[0], self.data.shape[1]
        x = jnp.clip((lat - self.lat0_deg) / self.step_deg, 0, n_lat - 1 - 1e-9)
        y = jnp.clip(lon / self.step_deg, 0, n_lon1 - 1 - 1e-9)
        i, j = jnp.floor(x).astype(int), jnp.floor(y).astype(int)
        return i, j, (x - i)[..., None], (y - j)[..., None]

    def lookup_error_covariance(self, r_ecef):
        """The stored error covariance of the cell each ECEF position lies in, (..., 3, 3)."""
        i, j, _, _ = self._cell(r_ecef)
        return self.error_covariance[i, j]

    def lookup(self, r_ecef):
        """Bilinear interpolation of the stored unit vectors, renormalised."""
        i, j, fx, fy = self._cell(r_ecef)
        d = self.data.astype(float) / self.scale
        v = ((1 - fx) * (1 - fy) * d[i, j] + fx * (1 - fy) * d[i + 1, j]
             + (1 - fx) * fy * d[i, j + 1] + fx * fy * d[i + 1, j + 1])
        return v / jnp.linalg.norm(v, axis=-1, keepdims=True)


def build_field_map(radius_m, jd, inclination_deg=90.0, step_deg=0.5, max_degree=13,
                    quantise=True, model="IGRF-14", cell_error=False,
                    nodes="sampled") -> FieldMap:
    """Map IGRF unit vectors (ECEF) at one radius and date (Gießelmann 2006, §6.3.4): the
    model's unit vector at each node (``nodes="sampled"``, the thesis's map), or the nodes
    that make the flight lookup closest to the model over the cells (``"least-squares"``,
    ``least_squares_nodes``); with ``cell_error`` the map's error covariance per cell beside
    it (``cell_error_covariance``)."""
    lat_max = 90.0 - abs(90.0 - inclination_deg)
    n_half = int(np.ceil(lat_max / step_deg))
    lats = np.arange(-n_half, n_half + 1) * step_deg
    def unit_field(r):
        return _igrf_unit(r, jd, max_degree, model)

    if nodes == "least-squares":
        u = least_squares_nodes(unit_field, radius_m, float(lats[0]), step_deg, len(lats))
    else:
        lons = np.arange(0.0, 360.0 + step_deg / 2, step_deg)
        r = radius_m * _unit_position(*np.meshgrid(np.radians(lats), np.radians(lons),
                                                   indexing="ij"))
        u = unit_field(r.reshape(-1, 3)).reshape(r.shape)
    data = np.round(u * 10_000).astype(np.int16) if quantise else u * 10_000
    fmap = FieldMap(jnp.asarray(data), float(lats[0]), step_deg)
    if not cell_error:
        return fmap
    return dataclasses.replace(fmap, error_covariance=jnp.asarray(cell_error_covariance(
        fmap, radius_m, jd, max_degree, model)))


def _igrf_unit(r_ecef, jd, max_degree, model):
    """The model's unit field vectors (ECEF) at positions (n, 3) on one date."""
    b = igrf_ecef(r_ecef, np.full(len(r_ecef), jd), max_degree, model)
    return b / np.linalg.norm(b, axis=-1, keepdims=True)


def _unit_position(lat, lon):
    """Unit position vectors (ECEF) at geocentric latitudes and longitudes [rad]."""
    return np.stack(np.broadcast_arrays(np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon),
                                        np.sin(lat)), -1)


def _cell_quadrature(lat0_deg, step_deg, n_cells_lat, n_cells_lon, samples):
    """Gauss-Legendre points of every cell: (lat, lon) [rad] as (n_lat, n_lon, s, s) arrays,
    the fractions (s,) of the rule on [0, 1] and its weights (s,) (Abramowitz & Stegun 1964,
    25.4.29)."""
    x, w = np.polynomial.legendre.leggauss(samples)
    frac = (x + 1) / 2
    lat = np.radians(lat0_deg + (np.arange(n_cells_lat)[:, None] + frac) * step_deg)
    lon = np.radians((np.arange(n_cells_lon)[:, None] + frac) * step_deg)
    return (lat.reshape(n_cells_lat, 1, samples, 1), lon.reshape(1, n_cells_lon, 1, samples),
            frac, w / 2)


def least_squares_nodes(unit_field, radius_m, lat0_deg, step_deg, n_lat, samples=4):
    """The node vectors d of a bilinear map whose interpolant is closest to a field over the
    cells: the L2 projection onto the bilinear elements of the grid (de Boor 1978, A Practical
    Guide to Splines, ch. XIV, least-squares approximation by splines),

        min_d sum_ij integral_0^1 integral_0^1 |sum_c N_c(fx, fy) d_c - u(fx, fy)|^2 dfx dfy,

    N_c the four bilinear weights of a cell's corners, the integrals by the Gauss-Legendre
    rule of ``cell_error_covariance`` (``samples`` per side), longitude periodic. Its normal
    equations (M^T W M) d = M^T W u (M the interpolation weights at the quadrature points, W
    theirs) are the elements' mass matrix: symmetric positive definite and sparse (nine
    nodes a row), solved directly per component. A sampled map's bilinear interpolation
    errs by about -(h^2 / 2)(fx (1 - fx) u_xx + fy (1 - fy) u_yy) across each cell, of one
    sign from cell to cell where the field's curvature keeps its sign; the projection leaves
    an error orthogonal to every N_c, of either sign inside each cell.
    ``unit_field(r_ecef (n, 3)) -> (n, 3)``; returns (n_lat, n_lon + 1, 3), the last column
    repeating the first, before storage and the lookup's renormalisation."""
    from scipy import sparse
    from scipy.sparse.linalg import spsolve

    n_lon = int(round(360.0 / step_deg))
    la, lo, frac, w = _cell_quadrature(lat0_deg, step_deg, n_lat - 1, n_lon, samples)
    r = radius_m * _unit_position(la, lo).reshape(-1, 3)
    u = unit_field(r)
    i, j, a, b = (g.ravel() for g in np.meshgrid(np.arange(n_lat - 1), np.arange(n_lon),
                                                 np.arange(samples), np.arange(samples),
                                                 indexing="ij"))
    fx, fy = frac[a], frac[b]
    corners = np.stack([i * n_lon + j, (i + 1) * n_lon + j, i * n_lon + (j + 1) % n_lon,
                        (i + 1) * n_lon + (j + 1) % n_lon], -1)
    weights = np.stack([(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy], -1)
    M = sparse.csr_matrix((weights.ravel(), (np.repeat(np.arange(len(i)), 4), corners.ravel())),
                          shape=(len(i), n_lat * n_lon))
    MtW = M.T.multiply(w[a] * w[b]).tocsc()
    d = spsolve((MtW @ M).tocsc(), MtW @ u).reshape(n_lat, n_lon, 3)
    return np.concatenate([d, d[:, :1]], 1)


CELL_SAMPLES = 4
"""Gauss-Legendre points per side of a cell at which ``cell_error_covariance`` compares the
map with IGRF."""


def cell_error_covariance(fmap: FieldMap, radius_m, jd, max_degree=13, model="IGRF-14",
                          samples=CELL_SAMPLES) -> np.ndarray:
    """The map's error per cell as the ground computes it with the map (both known there):
    e = u_map(r) - u_IGRF(r) of the flight lookup (interpolation, int16 storage and
    renormalisation) against the unit vector of the full model at the map's radius and date,
    and its second moment over the cell (its mean over the cell's area in latitude and
    longitude: where in the cell the track will cross is not known beforehand),

        C_ij = integral_0^1 integral_0^1 e e^T dfx dfy
             ~ sum_{a,b} w_a w_b e(lat_i + x_a h, lon_j + x_b h) e(...)^T

    by Gauss-Legendre quadrature on [0, 1] (nodes x_a, weights w_a, ``samples`` per side; e
    is smooth inside a cell, so that the rule converges fast: Abramowitz & Stegun 1964,
    25.4.29), h the grid step. (n_lat - 1, n_lon, 3, 3) on the ECEF axes [rad^2]; it does not
    hold a lookup's other errors (the Earth-rotation model it is looked up with, an orbit's
    radius away from the map's)."""
    n_lat, n_lon = fmap.data.shape[0] - 1, fmap.data.shape[1] - 1
    la, lo, _, weights = _cell_quadrature(fmap.lat0_deg, fmap.step_deg, n_lat, n_lon, samples)
    r = radius_m * _unit_position(la, lo).reshape(-1, 3)
    e = np.asarray(fmap.lookup(jnp.asarray(r))) - _igrf_unit(r, jd, max_degree, model)
    e = e.reshape(n_lat, n_lon, samples * samples, 3)
    w = np.outer(weights, weights).ravel()
    return np.einsum("k,ijka,ijkb->ijab", w, e, e)
