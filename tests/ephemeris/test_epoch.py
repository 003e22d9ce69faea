"""Facts of a scenario at epoch (adcskit.ephemeris.epoch) against the ephemeris table's first
row and the orbit's own elements."""

import math

import numpy as np
import pytest

from adcskit.ephemeris import epoch
from adcskit.ephemeris.table import build_ephemeris
from adcskit.scenario import load_scenario


@pytest.mark.parametrize("preset", ["compass1-detumble", "cubesat-3u"])  # SGP4, Kepler
def test_the_epoch_state_is_the_tables_first_row_bit_for_bit(preset):
    sc = load_scenario(preset)
    r, v = epoch.epoch_position_velocity(sc)
    eph = build_ephemeris(sc, 60.0)
    np.testing.assert_array_equal(r, eph.r_eci[0])
    np.testing.assert_array_equal(v, eph.v_eci[0])
    assert epoch.epoch_position_velocity(sc)[0] is r  # computed once per orbit and epoch


def test_a_kepler_orbits_size_and_inclination():
    sc = load_scenario("cubesat-3u")
    orb = sc.orbit
    el = epoch.kepler_elements(orb)
    assert el.a == orb.semi_major_axis_km * 1e3 and el.e == orb.eccentricity
    assert el.i == np.radians(orb.inclination_deg)
    assert epoch.semi_major_axis_m(sc) == pytest.approx(el.a, rel=1e-12)
    assert epoch.perigee_radius_m(sc) == pytest.approx(el.a * (1 - el.e), rel=1e-12)
    assert epoch.scenario_inclination_deg(sc) == orb.inclination_deg


def test_the_dipole_and_the_magnetic_equator_at_epoch():
    sc = load_scenario("compass1-detumble")
    assert 2.9e-5 < epoch.dipole_b0_t(sc) < 3.1e-5  # IGRF's B0, ~30 uT
    xi = epoch.magnetic_equator_inclination(sc)
    incl = math.radians(epoch.scenario_inclination_deg(sc))
    assert abs(xi - incl) < math.radians(12.0)  # the dipole axis is ~10 deg off the pole
