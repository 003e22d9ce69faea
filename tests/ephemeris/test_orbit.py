import numpy as np
import pytest

from adcskit.constants import MU_EARTH
from adcskit.ephemeris import orbit
from adcskit.ephemeris.time import parse_epoch, time_scales
from adcskit.scenario.tle import TLEError, parse_tle

L1 = "1 28892U 05043C   05318.17328418  .00000229  00000-0  58313-4 0   765"
L2 = "2 28892  98.1816 139.4794 0018343 119.4987 240.8056 14.59254957  2614"


def test_kepler_closed_form_matches_true_anomaly_ode():
    el = orbit.KeplerElements(6851e3, 0.0018, np.radians(97.4), 0.0, np.radians(101.58), 0.3)
    t = np.linspace(0, el.period_s, 400)
    r1, v1 = orbit.kepler_orbit(el, t)
    r2, v2 = orbit.kepler_orbit_ode(el, t)
    assert np.max(np.linalg.norm(r1 - r2, axis=1)) < 1.0
    assert np.max(np.linalg.norm(v1 - v2, axis=1)) < 1e-3


def test_kepler_orbit_conserves_energy_and_closes():
    el = orbit.KeplerElements(7000e3, 0.1, 1.0, 0.5, 0.2, 0.1)
    t = np.linspace(0, el.period_s, 100)
    r, v = orbit.kepler_orbit(el, t)
    energy = 0.5 * np.sum(v**2, 1) - MU_EARTH / np.linalg.norm(r, axis=1)
    np.testing.assert_allclose(energy, -MU_EARTH / (2 * el.a), rtol=1e-12)
    np.testing.assert_allclose(r[-1], r[0], atol=1e-5)


def test_j2_makes_the_compass1_orbit_sun_synchronous():
    # The node of a sun-synchronous orbit regresses at 360 deg / 365.2422 days (0.9856 deg/day).
    el = orbit.KeplerElements(7070.8e3, 0.0018343, np.radians(98.182), 0.0, 0.0, 0.0)
    draan, _, _ = orbit.j2_secular_rates(el)
    assert abs(np.degrees(draan) * 86400 - 0.9856) < 0.01


def test_sgp4_teme_equals_the_sgp4_package():
    from sgp4.api import WGS72, Satrec

    ts = time_scales(parse_epoch("2005-11-14T04:09:31.753Z"), np.linspace(0, 6000, 50))
    r, v = orbit.sgp4_teme(parse_tle(L1, L2), ts.jd_utc)
    sat = Satrec.twoline2rv(L1, L2, WGS72)
    for k in (0, 17, 49):
        e, rr, vv = sat.sgp4(ts.jd_utc[0][k], ts.jd_utc[1][k])
        assert e == 0
        np.testing.assert_array_equal(r[k], np.array(rr) * 1e3)
        np.testing.assert_array_equal(v[k], np.array(vv) * 1e3)


def test_sgp_against_sgp4_at_epoch_and_after_two_weeks():
    """SGP (Spacetrack Report No. 3) against the sgp4 package's SGP4 from the same Compass-1
    TLE: the two share the secular and J2 short-period theory, so at epoch and over an orbit
    they agree to tens of metres; over two weeks they part, "dominantly in the along-track
    component" (Gießelmann 2006, §6.3.1), here by a few km for this low-drag element set."""
    sat = orbit.parse_tle(L1, L2)
    days = np.array([0.0, 0.02, 0.07, 14.0])
    jd = (np.full(4, sat.jdsatepoch), sat.jdsatepochF + days)
    r1, v1 = orbit.sgp_teme(sat, jd)
    r4, v4 = orbit.sgp4_teme(sat, jd)
    dr = r1 - r4
    assert np.linalg.norm(dr[:3], axis=1).max() < 100.0
    assert np.linalg.norm(v1[:3] - v4[:3], axis=1).max() < 10.0
    along = v4[3] / np.linalg.norm(v4[3])
    radial = r4[3] / np.linalg.norm(r4[3])
    cross = np.cross(radial, along)
    parts = np.abs([dr[3] @ along, dr[3] @ radial, dr[3] @ cross])
    assert 1e3 < parts[0] < 50e3 and parts[0] > 3 * parts[1:].max()


def test_teme_to_gcrs_matches_astropy():
    astropy = pytest.importorskip("astropy")  # noqa: F841
    import astropy.units as u
    from astropy.coordinates import (
        GCRS,
        ITRS,
        TEME,
        CartesianDifferential,
        CartesianRepresentation,
    )
    from astropy.time import Time

    from adcskit.constants import OMEGA_EARTH
    from adcskit.ephemeris.time import gcrs_to_itrs_matrix

    ts = time_scales(parse_epoch("2005-11-14T04:09:31.753Z"), np.linspace(0, 6000, 7))
    r_teme, v_teme = orbit.sgp4_teme(parse_tle(L1, L2), ts.jd_utc)
    r, v = orbit.teme_to_gcrs(r_teme, v_teme, ts)
    t = Time(ts.jd_utc[0], ts.jd_utc[1], format="jd", scale="utc")
    rep = CartesianRepresentation(r_teme.T * u.m, differentials=CartesianDifferential(
        v_teme.T * u.m / u.s))
    itrs = TEME(rep, obstime=t).transform_to(ITRS(obstime=t))
    g = itrs.transform_to(GCRS(obstime=t))
    assert np.max(np.linalg.norm(r - g.cartesian.xyz.to_value(u.m).T, axis=1)) < 1.0
    # Earth-fixed velocity: ours v_itrs = R v_gcrs - w_E x r_itrs against astropy's TEME->ITRS.
    R = gcrs_to_itrs_matrix(ts)
    r_itrs = np.einsum("nij,nj->ni", R, r)
    v_itrs = np.einsum("nij,nj->ni", R, v) - np.cross([0, 0, OMEGA_EARTH], r_itrs)
    # Velocities agree to below 1 mm/s (1.4e-7 of the orbital speed; the loop uses v only for
    # the orbit frame and the drag wind). The residual is the rigid rotation w_E x r used here
    # against astropy's finite-differenced frame transformations: 0.26 mm/s Earth-fixed, a
    # steady 1.0 mm/s in GCRS.
    assert np.max(np.linalg.norm(v_itrs - itrs.velocity.d_xyz.to_value(u.m / u.s).T, 1)) < 1e-3
    v_ref = g.velocity.d_xyz.to_value(u.m / u.s).T
    assert np.max(np.linalg.norm(v - v_ref, axis=1)) < 2e-3


@pytest.mark.parametrize("bad, match", [
    (L1[:-1] + "0", "checksum"),
    (L1[:40], "69 characters"),
    ("2" + L1[1:], "starting with '1 '"),
])
def test_malformed_tle_is_refused(bad, match):
    with pytest.raises(TLEError, match=match):
        parse_tle(bad, L2)
