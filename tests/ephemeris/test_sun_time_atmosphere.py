import numpy as np
import pytest

from adcskit.constants import OMEGA_EARTH, R_EARTH_EQUATORIAL
from adcskit.ephemeris import atmosphere, sun
from adcskit.ephemeris.orbit import KeplerElements, kepler_orbit
from adcskit.ephemeris.time import (
    earth_rotation_angle,
    gcrs_to_itrs_matrix,
    parse_epoch,
    time_scales,
)

EPOCH = parse_epoch("2005-11-14T04:09:31.753Z")


def test_sun_direction_matches_astropy():
    pytest.importorskip("astropy")
    import astropy.units as u
    from astropy.coordinates import get_sun
    from astropy.time import Time

    ts = time_scales(EPOCH, np.linspace(0, 3 * 365.25 * 86400, 60))
    s = sun.sun_direction_gcrs(ts)
    ref = get_sun(Time(ts.jd_utc[0], ts.jd_utc[1], format="jd", scale="utc"))
    ref = ref.cartesian.xyz.to_value(u.m).T
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    angle = np.degrees(np.arccos(np.clip(np.sum(s * ref, 1), -1, 1)))
    assert angle.max() < 0.01


def test_time_scales_and_earth_rotation_match_astropy():
    pytest.importorskip("astropy")
    import astropy.units as u
    from astropy.coordinates import GCRS, ITRS, CartesianRepresentation
    from astropy.time import Time

    ts = time_scales(EPOCH, np.array([0.0, 3600.0, 86400.0]))
    t = Time(ts.jd_utc[0], ts.jd_utc[1], format="jd", scale="utc")
    np.testing.assert_allclose(ts.jd_tt[0] + ts.jd_tt[1], t.tt.jd, atol=1e-9)  # < 0.1 ms
    np.testing.assert_allclose(ts.jd_ut1[0] + ts.jd_ut1[1], t.ut1.jd, atol=2e-9)
    np.testing.assert_allclose(earth_rotation_angle(ts), t.earth_rotation_angle("tio").rad,
                               atol=1e-8)
    r_gcrs = np.array([[7000e3, 1000e3, -2000e3]] * 3)
    ours = np.einsum("nij,nj->ni", gcrs_to_itrs_matrix(ts), r_gcrs)
    ref = GCRS(CartesianRepresentation(r_gcrs.T * u.m), obstime=t).transform_to(ITRS(obstime=t))
    assert np.max(np.abs(ours - ref.cartesian.xyz.to_value(u.m).T)) < 1.0  # m at 7400 km


def test_shadow_models_agree_on_entry_and_exit():
    # RAAN 214.6 deg (the original UWE-1 orbit) sees eclipses in November 2005.
    el = KeplerElements(7070.8e3, 0.0, np.radians(98.18), np.radians(214.62), 0.0, 0.0)
    t = np.arange(0, 2 * el.period_s, 0.5)
    r, _ = kepler_orbit(el, t)
    ts = time_scales(EPOCH, t)
    sun_pos = sun.sun_position_gcrs(ts)
    cyl = sun.cylindrical_illumination(r, sun_pos / np.linalg.norm(sun_pos, axis=1, keepdims=True))
    con = sun.conical_illumination(r, sun_pos)
    edges_cyl = t[np.nonzero(np.diff(cyl))[0]]
    edges_half = t[np.nonzero(np.diff(con < 0.5))[0]]  # middle of the penumbra
    assert len(edges_cyl) == len(edges_half) >= 2
    assert np.max(np.abs(edges_cyl - edges_half)) < 10.0
    penumbra = t[(con > 0) & (con < 1)]
    assert 0 < np.diff(penumbra).size  # a penumbra exists, some seconds long
    umbra_frac = np.mean(con == 0)
    assert abs(umbra_frac - np.mean(cyl == 0)) < 0.01


def test_exponential_atmosphere():
    """Pareschi et al. (2024) eq. 14 constants; the band table is continuous at 450 km."""
    assert atmosphere.exponential_density(450e3) == pytest.approx(1.585e-12)
    assert atmosphere.exponential_density(450e3 + 60.828e3) == pytest.approx(1.585e-12 / np.e)
    np.testing.assert_allclose(atmosphere.tabulated_exponential_density(475e3),
                               atmosphere.exponential_density(475e3), rtol=1e-12)
    # band edges: the value from below at 500 km is within 5 % of the next band's rho0
    below = atmosphere.tabulated_exponential_density(499.999e3)
    assert abs(below / 6.967e-13 - 1) < 0.05


def test_msis_density_runs_offline_with_explicit_indices():
    dates = np.array(["2005-11-14T04:00"] * 2, dtype="datetime64[ns]")
    rho = atmosphere.msis_density(dates, np.zeros(2), np.zeros(2), np.array([400e3, 700e3]),
                                  150.0, 150.0, 15.0)
    assert 1e-12 < rho[0] < 1e-11  # 400 km at moderate activity
    assert 1e-14 < rho[1] < 1e-13
    assert rho[0] > 10 * rho[1]


def test_relative_wind_on_the_equator():
    r = np.array([R_EARTH_EQUATORIAL + 500e3, 0.0, 0.0])
    v = np.array([0.0, 7600.0, 0.0])
    np.testing.assert_allclose(atmosphere.relative_wind(r, v),
                               [0, 7600.0 - OMEGA_EARTH * r[0], 0], rtol=1e-15)
