"""The design values of both documents, reproduced by ``adcskit.design`` and
``adcskit.synthesis`` (the issue's table).

Differences, measured and explained:
- LQR K (eq. 7.8): within 0.2 % when the plant matrix carries the physically consistent signs
  of eq. 2.36/2.40 (the printed eq. 2.70 has +3 sigma_2 w0^2 in pitch, an unstable pitch; with
  it K is up to 20.6 % off, K_1,6 and K_3,4) and i_m = 98.18 - 10.26 = 87.92 deg.
- Floquet multipliers (q = 20000): 0.0559 +- 0.0386i, 0.0149, 0.0009 (published 0.0549 +-
  0.0407i, 0.0148, 0.0009); max 0.0679 against 0.0684. Reduced-yaw gains (eq. 7.9): 0.2971
  against 0.2892 (-0.2922 +- 0.054i against -0.2552 +- 0.136i): the document's model of G(t)
  or i_m must differ slightly; within 3 %.
- B0 of the IGRF-14 degree-1 field at 2005.0 is 30034.1 nT (published 30036.74 with IGRF-10's
  provisional 2005 coefficients); co-elevation 169.748 (169.74), longitude 108.195 (108.22).
- Sun coverage: eq. 4.52 prints "arccot sqrt 2" but its value 54.73 deg is atan(sqrt 2).
- Table 4.5 time constants from L / R(T): 325.8 and 162.2 us against 320.37 and 160.71 us.
- Table 3.5 solar pressure 2.63e-9 N m uses the perihelion flux 1428 W/m^2 of Table 3.4.
"""

import math

import erfa
import numpy as np
import pytest

from adcskit.calculators import sizing
from adcskit.calculators.magnetorquer import magnetorquer_table
from adcskit.calculators.presets import PRESETS
from adcskit.calculators.stability import gg_stability
from adcskit.fsw.control import K_LQR_COMPASS1, K_LQR_REDUCED_YAW
from adcskit.synthesis.default_gains import bdot_bound, normalised_bdot_gain
from adcskit.synthesis.linear import open_loop_poles, pole_placement, small_angle_model
from adcskit.synthesis.lqr import compass1_lqr

C1 = PRESETS["compass1"]


def compass1(**kw):
    return compass1_lqr(C1.orbit_inertia, C1.semi_major_axis_m, C1.incl_mag_rad, C1.b0_t, **kw)


def test_gg_stability_regions():
    assert gg_stability(*C1.orbit_inertia, C1.mean_motion)["region"] == "A"
    m = PRESETS["microsat"]
    r = gg_stability(*m.orbit_inertia, m.mean_motion)
    assert r["region"] == "unstable" and not r["conditions"]["pitch_2_37"]  # Pareschi §6.4


def test_pareschi_open_loop_poles_and_pole_placement():
    m = PRESETS["microsat"]
    A, B = small_angle_model(m.inertia_body, m.mean_motion)
    poles = open_loop_poles(A)
    np.testing.assert_allclose(np.sort(np.abs(poles.imag))[::-1][[0, 2]], [0.0011, 0.0002],
                               atol=0.6e-4)  # eq. 43 prints one significant figure
    np.testing.assert_allclose(poles.real, 0.0, atol=1e-12)
    target = [-0.02 + 0.1j, -0.02 - 0.1j, -0.01 + 0.06j, -0.01 - 0.06j, -0.05 + 0.1j,
              -0.05 - 0.1j]  # eq. 44
    K, _ = pole_placement(A, B, target)
    placed = np.linalg.eigvals(A - B @ K)
    np.testing.assert_allclose(np.sort_complex(placed), np.sort_complex(np.array(target)),
                               atol=1e-9)


def test_lqr_gain_and_multipliers_of_eq_7_8():
    r = compass1()
    np.testing.assert_allclose(r["K"], np.asarray(K_LQR_COMPASS1), rtol=2e-3, atol=1e-9)
    assert r["max_multiplier_abs"] == pytest.approx(0.0684, rel=0.02)
    mu = r["floquet_multipliers"]
    assert abs(mu[0] - (0.0549 + 0.0407j)) < 0.004 or abs(mu[0] - (0.0549 - 0.0407j)) < 0.004
    np.testing.assert_allclose(np.abs(mu[2:4]), [0.0148, 0.0009], atol=2e-4)


def test_printed_plant_matrix_does_not_give_eq_7_8():
    """The signs of eq. 2.70 as printed (an unstable pitch) give another gain: its entries
    differ from eq. 7.8 by up to a fifth, a hundred times the 0.2 % of the physical signs."""
    ref = np.asarray(K_LQR_COMPASS1)
    big = ref != 0
    off = np.abs(compass1(printed=True)["K"][big] / ref[big] - 1)
    assert off.max() > 0.1


def test_reduced_yaw_gains_of_eq_7_9():
    r = compass1(K=np.asarray(K_LQR_REDUCED_YAW))
    assert r["max_multiplier_abs"] == pytest.approx(0.2892, rel=0.03)
    assert r["floquet_multipliers"][0].real < 0


def test_floquet_sweep_of_fig_7_5():
    qs = [10.0, 100.0, 1000.0, 10000.0, 19000.0, 20000.0, 21000.0, 27000.0, 28000.0, 31000.0]
    mu = np.array([compass1(q=q)["max_multiplier_abs"] for q in qs])
    assert np.all(mu[:-1] < 1) and mu[-1] > 1  # stable for 10 < q < 28000, not beyond
    assert qs[int(np.argmin(mu))] == 20000.0


def test_bdot_gains():
    assert bdot_bound(0.052, 0.328, 4.65e-5) == pytest.approx(3409.4, abs=0.1)
    m = PRESETS["microsat-stowed"]
    k_w = normalised_bdot_gain(m.mean_motion, math.radians(m.xi_deg), 8.1667)
    assert k_w == pytest.approx(0.0363, abs=5e-5)


def test_magnetorquer_tables_4_3_4_5_4_6():
    t = magnetorquer_table()
    expected = {"-60": (89.02, 50.55, 105.25, 227.48), "0": (116.21, 38.72, 80.62, 174.24),
                "50": (138.87, 32.4, 67.46, 145.8), "100": (161.53, 27.86, 58.00, 125.37)}
    for temp, (R, i, m, p) in expected.items():
        row = t["temperatures"][temp]
        assert row["resistance_ohm"] == pytest.approx(R, abs=0.01)
        assert row["current_ma"] == pytest.approx(i, abs=0.01)
        assert row["dipole_mam2"] == pytest.approx(m, abs=0.01)
        assert row["power_mw"] == pytest.approx(p, abs=0.02)
    assert t["time_constant_us"]["max"] == pytest.approx(320.37, rel=0.02)
    assert t["time_constant_us"]["min"] == pytest.approx(160.71, rel=0.02)
    assert t["time_constant_us"]["mean"] == pytest.approx(240.54, rel=0.02)
    assert t["driver_resolution_am2"] == pytest.approx(7.943e-7, rel=1e-3)
    from adcskit.calculators.magnetorquer import coil_design

    d = coil_design()  # eq. 4.15-4.24 with Table 4.2 copper and the Table 4.3 coil
    assert d["mass_g"] == pytest.approx(18.56, rel=0.04)  # 17.9 g: bare wire of d = 0.15 mm
    # the producible dipole from 20 g and 250 mW (eq. 4.21) bounds Table 4.3's coldest value
    assert d["dipole_from_mass_power_am2"] == pytest.approx(0.105, rel=0.06)


def test_disturbance_budget_table_3_5():
    d = sizing.disturbance_budget(density_kg_m3=sizing.TABLE_3_5_DENSITY_KG_M3)
    assert d["drag_nm"] == pytest.approx(1.34e-7, rel=0.01)
    assert d["srp_nm"] == pytest.approx(2.62e-9, rel=0.01)
    assert d["dipole_nm"] == pytest.approx(4.59e-7, rel=0.01)
    assert d["total_nm"] == pytest.approx(5.95e-7, rel=0.01)


def test_sun_coverage():
    c = sizing.sun_coverage(60.0, 800.0)
    assert c["fov_gapless_deg"] == pytest.approx(54.73, abs=0.01)
    assert c["uncovered_fraction"] == pytest.approx(0.088, abs=0.001)
    assert c["uncovered_sr"] == pytest.approx(1.1026, abs=1e-4)
    assert c["earth_radius_deg"] == pytest.approx(62.68, abs=0.02)


def test_dipole_field_at_2005():
    d = sizing.dipole_field(sum(erfa.cal2jd(2005, 1, 1)))
    assert d["b0_nt"] == pytest.approx(30036.74, abs=5.0)
    assert d["coelevation_deg"] == pytest.approx(169.74, abs=0.02)
    assert d["east_longitude_deg"] == pytest.approx(108.22, abs=0.05)
    assert d["magnetic_equator_inclination_deg"] == pytest.approx(10.26, abs=0.02)
    assert d["dipole_moment_nt_m3"] == pytest.approx(7.79e24, rel=0.002)
