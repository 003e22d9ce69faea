"""Field maps of Gießelmann Figs. 3.4-3.7 from adcskit's IGRF evaluator."""

import numpy as np

from adcskit.calculators.field_maps import field_maps
from adcskit.ephemeris.igrf import dipole_field_strength, dipole_parameters


def test_maximum_total_field_at_700_km_is_the_published_047_gauss():
    """§3.3: 'the maximum total field strength of 0.47 Gauss' (two digits: +-0.005 G)."""
    r = field_maps(step_deg=1.0)
    assert abs(r["extremes"]["total"]["max_g"] - 0.47) <= 0.005


def test_degree_one_map_is_the_tilted_dipole_of_eq_3_6():
    """Degree 1: F = B0 (R/r)^3 sqrt(1 + 3 sin^2 lambda_m) (eq. 3.6), lambda_m the latitude
    from the dipole axis of eq. 3.17-3.18: checks X, Y, Z and their combination into F."""
    r = field_maps(max_degree=1, step_deg=10.0)
    b0, theta_m, phi_m = (float(x[0]) for x in dipole_parameters(2453826.5))
    axis = np.array([np.sin(theta_m) * np.cos(phi_m), np.sin(theta_m) * np.sin(phi_m),
                     np.cos(theta_m)])
    LON, LAT = np.meshgrid(np.radians(r["longitude_deg"]), np.radians(r["latitude_deg"]))
    u = np.stack([np.cos(LAT) * np.cos(LON), np.cos(LAT) * np.sin(LON), np.sin(LAT)], -1)
    lam_m = np.arcsin(np.abs(u @ axis))
    expected = dipole_field_strength(6378.135e3 + 700e3, lam_m, b0) / 1e-4
    np.testing.assert_allclose(r["maps_g"]["total"], expected, rtol=1e-12)


def test_components_point_the_way_geophysics_says():
    """Z (down) is positive over the north magnetic pole and negative over the south; X
    (north) is positive along the equator (the field points north); F is smallest over the
    South Atlantic (the anomaly Fig. 3.4 points out)."""
    r = field_maps(step_deg=2.0)
    lat = r["latitude_deg"]
    Z, X = r["maps_g"]["down"], r["maps_g"]["north"]
    assert np.all(Z[lat > 75] > 0) and np.all(Z[lat < -75] < 0)
    assert np.all(X[np.abs(lat) < 10] > 0)
    lat_min, lon_min = r["extremes"]["total"]["min_lat_lon_deg"]
    assert -45 < lat_min < 0 and -90 < lon_min < 0
