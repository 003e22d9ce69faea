"""Gains computed for a spacecraft that gives none, against the documents' published values."""

import numpy as np
import pytest

from adcskit.fsw.control import K_LQR_COMPASS1
from adcskit.scenario import load_scenario, scenario_from_dict
from adcskit.synthesis import default_gains


def test_bdot_gain_is_the_published_bound_of_eq_7_3():
    """Gießelmann (2006) §7.2.2: m_max 0.052 A m^2, |w| 0.328 rad/s, B_max 4.65e-5 T give
    |C| <= 3409.4 A m^2 s/T. Choose B0 so that the polar field at r is 4.65e-5 T."""
    r = 6978.137e3
    b0 = 4.65e-5 / (2 * (default_gains.R_EARTH_IGRF / r) ** 3)
    assert default_gains.polar_field_t(b0, r) == pytest.approx(4.65e-5, rel=1e-14)
    gain = default_gains.bdot_gain(0.052, 0.328, 1.1e-3, b0, r)
    assert gain == pytest.approx(-3409.4, rel=1e-4)
    # per-axis limits: the weakest coil sets the bound; at rest the field's turning rate 2 n
    assert default_gains.bdot_gain([0.2, 0.2, 0.052], 0.328, 1.1e-3, b0, r) == gain
    assert default_gains.bdot_gain(0.052, 0.0, 1.1e-3, b0, r) == pytest.approx(
        gain * 0.328 / 2.2e-3, rel=1e-12)


def test_lqr_synthesised_for_compass1_is_the_published_gain():
    """Compass-1's inertia and orbit (Table 7.1, §3.3.3) give the gains of eq. 7.8."""
    K = default_gains.lqr_gain_for((1.98e-3, 2.10e-3, 1.88e-3), 7070.8e3,
                                   np.radians(98.182 - 10.26), 30036.74e-9)
    published = np.asarray(K_LQR_COMPASS1)
    nonzero = published != 0
    assert np.all(K[~nonzero] == 0)
    np.testing.assert_allclose(K[nonzero], published[nonzero], rtol=5e-3)


def _without(name, table, key):
    data = load_scenario(name).model_dump(mode="json", exclude_none=True)
    data["fsw"][table].pop(key)
    return scenario_from_dict(data)


def test_a_scenario_without_lqr_gains_gets_them_from_its_own_orbit():
    """The hook of the law's from_config: the Compass-1 scenario with its gains removed gets K
    synthesised from its IGRF field at epoch, again eq. 7.8 to 0.5 %."""
    from adcskit.component import LoopClock
    from adcskit.components import build_law, computed_gains

    sc = _without("compass1-lqr-ideal", "lqr", "gains")
    K = np.asarray(build_law("controller", sc, LoopClock.of(sc)).K)
    published = np.asarray(K_LQR_COMPASS1)
    np.testing.assert_allclose(K[published != 0], published[published != 0], rtol=5e-3)
    assert computed_gains(sc) == {"fsw.lqr.gains": K.tolist()}


def test_a_scenario_without_bdot_gain_gets_the_bound():
    """The hook of the law's from_config: eq. 7.3 with this scenario's m_max, |w0| and perigee, and
    the document's IGRF-10 dipole B0 = 30036.74 nT of 2005 (§3.3.3; IGRF-14 agrees to 1e-3)."""
    from adcskit.component import LoopClock
    from adcskit.components import build_law
    from adcskit.constants import MU_EARTH
    from adcskit.ephemeris.orbit import parse_tle

    sc = _without("compass1-detumble-ideal", "bdot", "gain")
    tle = parse_tle(sc.orbit.tle_line1, sc.orbit.tle_line2)
    a = (MU_EARTH / (tle.no_kozai / 60.0) ** 2) ** (1 / 3)
    b_max = 2 * 30036.74e-9 * (6371.2e3 / (a * (1 - tle.ecco))) ** 3
    expected = -0.052 / (np.linalg.norm(sc.initial.w_bn_body_rad_s) * b_max)
    gain = build_law("controller", sc, LoopClock.of(sc)).gain
    assert float(gain) == pytest.approx(expected, rel=1e-3)


def _lqr_weighted(**weights):
    return scenario_from_dict({"base": "compass1-lqr-ideal", "fsw": {"lqr": weights}})


def test_lqr_weights_set_the_synthesised_gain_and_replace_the_named_one():
    """[fsw.lqr] weight_q, weight_k1, weight_k2 (Q of eq. 5.44): a file giving them over a base
    that names its gains drops those gains; the thesis's weights give the synthesised default
    bit for bit, another q the synthesis with that q; gains and a weight in one table are
    refused in one line."""
    from adcskit.component import LoopClock
    from adcskit.components import build_law
    from adcskit.ephemeris.epoch import (
        dipole_b0_t,
        magnetic_equator_inclination,
        semi_major_axis_m,
    )
    from adcskit.scenario import ScenarioError

    def gain(sc):
        return np.asarray(build_law("controller", sc, LoopClock.of(sc)).K)

    thesis = _lqr_weighted(weight_q=20000.0, weight_k1=0.001, weight_k2=1e-5)
    assert thesis.fsw.lqr.gains is None
    default = _without("compass1-lqr-ideal", "lqr", "gains")
    assert np.array_equal(gain(thesis), gain(default))
    sc = _lqr_weighted(weight_q=5000.0)
    inertia = np.diag(np.asarray(sc.spacecraft.inertia_kg_m2, float))
    expected = default_gains.lqr_gain_for(inertia, semi_major_axis_m(sc),
                                          magnetic_equator_inclination(sc), dipole_b0_t(sc),
                                          q=5000.0)
    assert np.array_equal(gain(sc), expected)
    assert not np.allclose(expected, gain(default), rtol=1e-3)
    data = load_scenario("compass1-lqr-ideal").model_dump(mode="json", exclude_none=True)
    data["fsw"]["lqr"]["weight_q"] = 5000.0
    with pytest.raises(ScenarioError, match=r"weight_q = 5000.0 with gains = 'compass1'.*"
                       "expected one of gains and the weights"):
        scenario_from_dict(data)


def test_lqr_logs_its_attitude_error_as_the_metrics_compute_it():
    """The law's logged attitude_error_deg (its true attitude against the orbit frame, in the
    loop) against the angle of results.metrics' rotation vector of A_BT (scipy, after the
    run) on the same samples."""
    from adcskit.results.metrics import attitude_error, target_frame
    from adcskit.simulate import run

    data = load_scenario("compass1-lqr-ideal").model_dump(mode="json", exclude_none=True)
    data["simulation"].update(duration_s=600.0)
    data["simulation"].pop("duration_orbits", None)
    sc = scenario_from_dict(data)
    ds = run(sc)
    after = np.degrees(np.linalg.norm(attitude_error(ds, target_frame(sc)), axis=1))
    assert after.min() > 1.0  # away from the identity, where the angle's derivative is lost
    np.testing.assert_allclose(ds["attitude_error_deg"].values, after, rtol=1e-12)
