import datetime as dt

import erfa
import numpy as np
import pytest

from adcskit.ephemeris import igrf

ppigrf = pytest.importorskip("ppigrf")


def test_igrf14_matches_ppigrf_at_random_points():
    rng = np.random.default_rng(2026)
    n = 150
    r_km = 6371.2 + rng.uniform(0, 1000, n)
    colat = rng.uniform(0.5, 179.5, n)
    lon = rng.uniform(-180, 180, n)
    years = rng.uniform(1990, 2030, n)
    worst = 0.0
    for k in range(n):
        y = int(years[k])
        date = dt.datetime(y, 1, 1) + dt.timedelta(days=(years[k] - y) * 365.0)
        jd = sum(erfa.dtf2d("UTC", date.year, date.month, date.day, date.hour, date.minute,
                            date.second + date.microsecond * 1e-6))
        ref = np.array([c.ravel()[0] for c in ppigrf.igrf_gc(r_km[k], colat[k], lon[k], date)])
        ours = np.array(igrf.igrf_spherical(r_km[k] * 1e3, np.radians(colat[k]),
                                            np.radians(lon[k]), jd)) * 1e9
        worst = max(worst, np.max(np.abs(ours - ref)))
    assert worst <= 0.1, worst


def test_ecef_rotation_and_field_magnitude():
    # At the geographic north pole the field is along -z and |B| equals |B_r|.
    jd = sum(erfa.cal2jd(2005, 11, 14))
    r = np.array([[0.0, 0.0, 7000e3]])
    b = igrf.igrf_ecef(r, jd, 1)
    g, _ = igrf.coefficients_at(jd)
    np.testing.assert_allclose(b[0], [0, 0, 2 * g[0, 1, 0] * 1e-9 * (6371.2 / 7000) ** 3],
                               atol=1e-9 * abs(g[0, 1, 1]) * 2)


def test_degree_one_igrf_is_the_centred_dipole():
    rng = np.random.default_rng(3)
    r = rng.normal(size=(50, 3))
    r *= (6371.2e3 + rng.uniform(0, 1e6, (50, 1))) / np.linalg.norm(r, axis=1, keepdims=True)
    jd = sum(erfa.cal2jd(2010, 6, 1))
    np.testing.assert_allclose(igrf.igrf_ecef(r, jd, 1), igrf.centred_dipole_ecef(r, jd),
                               atol=1e-15)


def test_dipole_parameters_of_epoch_2005():
    """Gießelmann (2006) §3.3.3 with IGRF-10 at 2005.0: B0 = 30036.74 nT, theta_m = 169.74 deg,
    phi_m = 108.22 deg. IGRF-14 carries the definitive DGRF-2005 coefficients, which differ
    from IGRF-10's provisional ones by a few nT in g_1^0, g_1^1, h_1^1."""
    b0, theta, phi = igrf.dipole_parameters(sum(erfa.cal2jd(2005, 1, 1)))
    assert abs(b0[0] * 1e9 - 30036.74) < 5.0
    assert abs(np.degrees(theta[0]) - 169.74) < 0.02
    assert abs(np.degrees(phi[0]) - 108.22) < 0.05


def test_igrf10_of_appendix_d_gives_the_thesis_dipole():
    """With the thesis's own coefficients (IGRF-10, Appendix D) §3.3.3's B0 = 30036.74 nT,
    theta_m = 169.74 deg and phi_m = 108.22 deg come out to every printed digit."""
    b0, theta, phi = igrf.dipole_parameters(sum(erfa.cal2jd(2005, 1, 1)), "IGRF-10")
    assert round(b0[0] * 1e9, 2) == 30036.74
    assert round(float(np.degrees(theta[0])), 2) == 169.74
    assert round(float(np.degrees(phi[0])), 2) == 108.22


def test_igrf10_and_igrf14_agree_to_their_revision_in_2005():
    """IGRF-10's provisional 2005 field and predicted secular variation against IGRF-14's
    definitive DGRF-2005 and its 2005-2010 change, at 700 km on 2005-11-14: the revision is
    tens of nT of a 20000-50000 nT field (under 0.2 %, under 0.1 deg in direction)."""
    u = np.random.default_rng(0).normal(size=(500, 3))
    r = (6378.137e3 + 700e3) * u / np.linalg.norm(u, axis=1, keepdims=True)
    jd = np.full(500, sum(erfa.cal2jd(2005, 11, 14)))
    b10, b14 = (igrf.igrf_ecef(r, jd, 13, m) for m in ("IGRF-10", "IGRF-14"))
    rel = np.linalg.norm(b10 - b14, axis=1) / np.linalg.norm(b14, axis=1)
    assert 1e-5 < rel.max() < 2e-3


def test_dipole_strength_and_orbit_dipole_magnitude_agree():
    """|B| of eq. 5.24 is eq. 3.6 with sin(lambda_m) = sin(u) sin(i_m)."""
    u = np.linspace(0, 2 * np.pi, 73)
    r, incl, b0 = 7070.8e3, np.radians(88.0), 30000e-9
    b = np.linalg.norm(igrf.orbit_dipole_field(u, r, incl, b0), axis=-1)
    lam = np.arcsin(np.sin(u) * np.sin(incl))
    np.testing.assert_allclose(b, igrf.dipole_field_strength(r, lam, b0), rtol=1e-14)


def test_dates_outside_igrf_are_refused():
    with pytest.raises(igrf.FieldModelError, match="outside IGRF-14"):
        igrf.coefficients_at(sum(erfa.cal2jd(2031, 1, 1)))
    outside = r"outside IGRF-10 \(2005-01-01 to 2010-01-01 UTC\)"
    with pytest.raises(igrf.FieldModelError, match=outside):
        igrf.coefficients_at(sum(erfa.cal2jd(2010, 6, 1)), "IGRF-10")
