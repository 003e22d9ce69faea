"""On-board reference models against the truth models of the ephemeris stage."""

import erfa
import jax.numpy as jnp
import numpy as np
import pytest

from adcskit.ephemeris import onboard
from adcskit.ephemeris.igrf import igrf_ecef
from adcskit.ephemeris.sun import sun_direction_gcrs
from adcskit.ephemeris.time import parse_epoch, time_scales

TS = time_scales(parse_epoch("2005-11-14T04:09:31Z"), np.linspace(0, 365 * 86400, 500))


def angle_deg(a, b):
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, -1)))


@pytest.mark.parametrize("constants, tol_deg", [("almanac", 0.01), ("thesis", 0.015)])
def test_low_precision_sun(constants, tol_deg):
    """Against the apparent Sun of date (GCRS truth rotated by the IAU 2006/2000A bias-
    precession-nutation matrix), over the Compass-1 mission year. The thesis' printed constants
    reach 0.013 deg (see ``low_precision_sun``); the almanac's meet 0.01 deg."""
    truth = np.einsum("nij,nj->ni", erfa.pnm06a(*TS.jd_tt), sun_direction_gcrs(TS))
    lp = np.asarray(onboard.low_precision_sun(TS.jd_utc[0] + TS.jd_utc[1], constants))
    assert angle_deg(lp, truth).max() < tol_deg


def test_gmst_and_gast():
    jd = TS.jd_ut1[0] + TS.jd_ut1[1]
    wrap = lambda x: np.angle(np.exp(1j * x))  # noqa: E731
    g_ref = erfa.gmst06(*TS.jd_ut1, *TS.jd_tt)
    assert np.abs(wrap(np.asarray(onboard.gmst(jd)) - g_ref)).max() < 1e-4
    gast_ref = erfa.gst06a(*TS.jd_ut1, *TS.jd_tt)
    err_gast = np.abs(wrap(np.asarray(onboard.gast(jd)) - gast_ref)).max()
    err_gmst_as_gast = np.abs(wrap(np.asarray(onboard.gmst(jd)) - gast_ref)).max()
    assert err_gast < 1e-5 < err_gmst_as_gast  # the equation of the equinoxes helps


@pytest.fixture(scope="module")
def maps():
    jd = sum(erfa.cal2jd(2005, 11, 14))
    radius = 6378.137e3 + 700e3
    return jd, radius, onboard.build_field_map(radius, jd, 98.18), onboard.build_field_map(
        radius, jd, 98.18, quantise=False)


def test_field_map_size_and_latitude_limit(maps):
    _, _, m, _ = maps
    # eq. 6.35: latitudes to 90 - |90 - 98.18| = 81.82 deg: 328 rows of 0.5 deg, 720 + 1 columns
    assert m.data.dtype == jnp.int16 and m.data.shape == (329, 721, 3)
    assert m.lat0_deg == pytest.approx(-82.0)


def test_field_map_against_full_igrf_and_its_int16_error(maps):
    jd, radius, m, m_float = maps
    rng = np.random.default_rng(3)
    lat = np.radians(rng.uniform(-81.8, 81.8, 2000))
    lon = rng.uniform(-np.pi, np.pi, 2000)
    r = radius * np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], -1)
    b = igrf_ecef(r, np.full(2000, jd))
    u = b / np.linalg.norm(b, axis=-1, keepdims=True)
    err = angle_deg(np.asarray(m.lookup(jnp.asarray(r))), u)
    assert err.max() < 0.1  # 0.5 deg grid, bilinear
    # the int16 formatting alone: unit vector * 1e4 rounded, |dx| <= 5e-5 per component;
    # eq. 6.38 puts the angle at about 0.005 deg
    q_err = angle_deg(np.asarray(m.lookup(jnp.asarray(r))), np.asarray(m_float.lookup(
        jnp.asarray(r))))
    assert 0.001 < q_err.max() < 0.006


def test_onboard_arrays_along_the_onboard_orbit():
    """The ephemeris stage's on-board references: SGP4 from the stored TLE (left in TEME),
    the low-precision Sun of date and the int16 field map at the on-board Earth-fixed
    position, against the truth arrays (GCRS)."""
    import tomllib

    from adcskit.ephemeris.table import build_ephemeris
    from adcskit.scenario import load_scenario, scenario_from_dict, to_toml

    data = tomllib.loads(to_toml(load_scenario("compass1-detumble-ideal")))
    data["fsw"]["onboard"] = {"orbit": "tle", "tle_line1": data["orbit"]["tle_line1"],
                              "tle_line2": data["orbit"]["tle_line2"], "sun": "low-precision",
                              "field": "map", "map_step_deg": 0.5}
    eph = build_ephemeris(scenario_from_dict(data), 3000.0)
    # TEME against GCRS: the same orbit seen in axes 0.07 deg apart (precession since J2000)
    pos = angle_deg(eph.onboard_r_eci, eph.r_eci)
    assert 0.03 < pos.max() < 0.1
    assert angle_deg(eph.onboard_sun_eci, eph.sun_eci).max() < 0.15
    b_truth = eph.b_eci / np.linalg.norm(eph.b_eci, axis=1, keepdims=True)
    assert angle_deg(eph.onboard_b_eci, b_truth).max() < 1.0  # map radius, GMST, axes
    # eclipse by the on-board models against the truth's cylindrical shadow: a few seconds apart
    # at entry and exit (1 s grid)
    assert np.count_nonzero(eph.onboard_eclipse != (eph.illumination == 0)) <= 10
    assert eph.onboard_eclipse.mean() > 0.1


@pytest.fixture(scope="module")
def coarse_map():
    """A 10 deg map and its cells' error covariance (IGRF-14, 2025, 520 km)."""
    jd, radius = sum(erfa.cal2jd(2025, 3, 21)), 6378.137e3 + 520e3
    m = onboard.build_field_map(radius, jd, 97.45, 10.0, cell_error=True)
    return jd, radius, m


def _cell_mean_brute_force(m, radius, jd, i, j, n=40):
    """Second implementation: the mean of e e^T over an n x n midpoint grid of cell (i, j)."""
    f = (np.arange(n) + 0.5) / n
    lat = np.radians(m.lat0_deg + (i + f) * m.step_deg)[:, None]
    lon = np.radians((j + f) * m.step_deg)[None, :]
    lat, lon = np.broadcast_arrays(lat, lon)
    r = radius * np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)],
                          -1).reshape(-1, 3)
    b = igrf_ecef(r, np.full(len(r), jd))
    e = np.asarray(m.lookup(jnp.asarray(r))) - b / np.linalg.norm(b, axis=-1, keepdims=True)
    return e.T @ e / len(e)


def test_cell_error_covariance_is_the_cells_mean_of_e_e_transpose(coarse_map):
    """Gauss-Legendre (4 x 4 points) against a 40 x 40 midpoint mean of the lookup's error in
    three cells (equator, mid-latitude, the last row): the midpoint rule's own error is
    O(1 / n^2) of the integrand's curvature, about 1e-3 relative at n = 40."""
    jd, radius, m = coarse_map
    C = np.asarray(m.error_covariance)
    n_lat = m.data.shape[0] - 1
    assert C.shape == (n_lat, m.data.shape[1] - 1, 3, 3)
    for i, j in ((n_lat // 2, 3), (n_lat // 2 + 4, 20), (n_lat - 1, 31)):
        ref = _cell_mean_brute_force(m, radius, jd, i, j)
        np.testing.assert_allclose(C[i, j], ref, atol=5e-3 * np.abs(ref).max())


def test_cell_error_covariance_is_symmetric_and_the_lookup_finds_its_cell(coarse_map):
    """Each cell's covariance is symmetric and positive semidefinite;
    ``lookup_error_covariance`` returns the stored one of the cell a position lies in."""
    _, radius, m = coarse_map
    C = np.asarray(m.error_covariance)
    np.testing.assert_allclose(C, np.swapaxes(C, -1, -2), atol=0)
    assert np.linalg.eigvalsh(C).min() > -1e-18
    i, j = 5, 7
    lat, lon = np.radians(m.lat0_deg + (i + 0.3) * m.step_deg), np.radians((j + 0.6) * m.step_deg)
    r = radius * np.array([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])
    np.testing.assert_array_equal(np.asarray(m.lookup_error_covariance(jnp.asarray(r))), C[i, j])


def test_cell_error_falls_as_the_fourth_power_of_the_grid_step():
    """Bilinear interpolation's error is O(h^2) (its leading term -(h^2 / 2) (fx (1 - fx)
    u_xx + fy (1 - fy) u_yy)), so its covariance is O(h^4): halving the step of an unquantised
    map of the tilted dipole (IGRF degree 1) divides the mean trace of the cells within 60 deg
    of the equator by 16. The ratio's tolerance, 10 %, is the next term's share at h = 10 deg,
    O(h^2) relative."""
    jd, radius = sum(erfa.cal2jd(2025, 3, 21)), 6378.137e3 + 520e3
    traces = []
    for h in (10.0, 5.0):
        m = onboard.build_field_map(radius, jd, 97.45, h, max_degree=1, quantise=False,
                                    cell_error=True)
        south = m.lat0_deg + np.arange(m.data.shape[0] - 1) * h
        band = (south >= -60.0) & (south + h <= 60.0)
        traces.append(np.trace(np.asarray(m.error_covariance)[band], axis1=-2, axis2=-1).mean())
    assert traces[0] / traces[1] == pytest.approx(16.0, rel=0.10)


def _lat_lon(r):
    """Geocentric latitude and longitude [rad] of ECEF positions."""
    return np.arcsin(r[:, 2] / np.linalg.norm(r, axis=-1)), np.arctan2(r[:, 1], r[:, 0])


def test_least_squares_nodes_of_a_longitude_wave_are_its_l2_projection():
    """Analytic case: u = (cos k lon, sin k lon, 1), k = 3, on a 10 deg grid. Along longitude
    the projection onto periodic linear elements has the circulant mass matrix (h / 6)(1, 4,
    1) and the loads h sinc^2(theta / 2) cos(k lon_j) (theta = k h), so its nodes are
    A cos(k lon_j), A = 3 sinc^2(theta / 2) / (2 + cos theta); along latitude a constant is
    its own projection. A ~ 1 + theta^2 / 12 > 1: the peaks that a sampled map's chords
    cut are restored. The tolerance, 1e-9, is far above the 4-point Gauss rule's error
    (~1e-11 at theta = 0.52)."""
    k, h = 3, 10.0
    theta = k * np.radians(h)
    amplitude = 3 * np.sinc(theta / 2 / np.pi) ** 2 / (2 + np.cos(theta))

    def wave(r):
        _, lon = _lat_lon(r)
        return np.stack([np.cos(k * lon), np.sin(k * lon), np.ones_like(lon)], -1)

    d = onboard.least_squares_nodes(wave, 7.0e6, -80.0, h, 17)
    lon = np.radians(np.arange(37) * h)
    expected = np.stack([amplitude * np.cos(k * lon), amplitude * np.sin(k * lon),
                         np.ones_like(lon)], -1)
    assert d.shape == (17, 37, 3)
    np.testing.assert_allclose(d, np.broadcast_to(expected, d.shape), atol=1e-9)


def test_least_squares_nodes_reproduce_a_field_of_the_maps_own_elements():
    """A field that is itself bilinear on the grid (random node values, periodic in
    longitude, interpolated by scipy) is its own projection: the nodes come back exact."""
    from scipy.interpolate import RegularGridInterpolator

    rng = np.random.default_rng(7)
    h, lat0, n_lat = 15.0, -75.0, 11
    nodes = rng.normal(size=(n_lat, 24, 3))
    periodic = np.concatenate([nodes, nodes[:, :1]], 1)
    grid = RegularGridInterpolator((lat0 + h * np.arange(n_lat), h * np.arange(25)), periodic)

    def bilinear(r):
        lat, lon = _lat_lon(r)
        return grid(np.stack([np.degrees(lat), np.mod(np.degrees(lon), 360.0)], -1))

    np.testing.assert_allclose(onboard.least_squares_nodes(bilinear, 7.0e6, lat0, h, n_lat),
                               periodic, atol=1e-10)


def test_a_least_squares_map_errs_less_than_the_sampled_one():
    """The projection minimises the cells' mean squared lookup error over all node values, the
    sampled nodes included: on a 5 deg IGRF map (unquantised, so that storage is not in it)
    its mean error covariance trace is below the sampled map's; measured there 0.18 of it (the
    2.5 deg map of cubesat-3u-no-tracker: 0.0085 against 0.021 deg RMS along its orbit)."""
    jd, radius = sum(erfa.cal2jd(2025, 3, 21)), 6378.137e3 + 520e3
    trace = {}
    for nodes in ("sampled", "least-squares"):
        m = onboard.build_field_map(radius, jd, 97.45, 5.0, quantise=False, cell_error=True,
                                    nodes=nodes)
        trace[nodes] = np.trace(np.asarray(m.error_covariance), axis1=-2, axis2=-1).mean()
    assert trace["least-squares"] < trace["sampled"]
