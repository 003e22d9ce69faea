"""Coil driver of Gießelmann §4.1.7: current source (eq. 4.33) and PWM bridge, Table 4.6."""

import math

import numpy as np
import pytest

from adcskit.calculators.coil_driver import (
    current_source_response,
    driver_comparison,
    driver_table,
    linear_loop,
    pwm_steady_state,
    settling_time_s,
)


def test_table_4_6():
    t = driver_table()
    assert t["max_current_ma"] == pytest.approx(25.0, abs=0.5)
    assert abs(t["max_dipole_mam2"] - 52.05) <= 0.005
    assert abs(t["current_resolution_ua"] - 0.381) <= 0.0005
    assert abs(t["dipole_resolution_uam2"] - 0.794) <= 0.0005


def test_settled_current_is_u_in_over_r_for_every_coil():
    """Eq. 4.33 and Fig. 4.9: 10 mA for R = 100 Ohm, U_in = 1 V, whatever R_c and L."""
    r = driver_comparison()
    assert len(r["cases"]) == 6
    for case in r["cases"]:
        assert case["source_final_ma"] == pytest.approx(10.0, rel=1e-6)


def test_without_rails_the_loop_is_the_analytic_second_order_step():
    """L i'' + r i' + w_t R i = w_t U_in from rest: i = I [1 - e^(-a t) (cos w_d t +
    a / w_d sin w_d t)] with a = r / 2L, w_d = sqrt(w_n^2 - a^2). The default step (100 per
    natural period) keeps RK4 within 1e-7 A (1e-5 of the final current)."""
    rc, L, gbw = 116.21, 27.6e-3, 2e5
    t, i = current_source_response(rc, L, gbw_hz=gbw, u_max_v=1e9, u_min_v=-1e9,
                                   duration_s=2e-3)
    lin = linear_loop(rc, L, gbw_hz=gbw)
    a, w_n = float(lin["decay_rate_1_s"]), float(lin["natural_frequency_rad_s"])
    w_d = math.sqrt(w_n**2 - a**2)
    exact = 0.01 * (1 - np.exp(-a * t) * (np.cos(w_d * t) + a / w_d * np.sin(w_d * t)))
    np.testing.assert_allclose(i[:, 0], exact, rtol=0, atol=1e-7)


def test_settling_time_of_a_first_order_rise_is_ln50_tau():
    t = np.linspace(0, 10e-3, 200001)
    i = 1 - np.exp(-t / 1e-3)
    assert float(settling_time_s(t, i[:, None], 1.0)[0]) == pytest.approx(
        math.log(50) * 1e-3, rel=1e-4)


def test_pwm_steady_state_matches_a_switched_rl_simulation():
    """Mean and ripple of the closed forms against the RL circuit switched for 40 periods
    (exact exponential segments)."""
    duty, rc, L, U, f = 0.3, 116.21, 27.6e-3, 4.5, 80e3
    tau, T = L / rc, 1 / f
    i, samples = 0.0, []
    for _ in range(400):
        for level, span in ((U / rc, duty * T), (0.0, (1 - duty) * T)):
            s = np.linspace(0, span, 51)[1:]
            seg = level + (i - level) * np.exp(-s / tau)
            samples.append((seg, span / 50))
            i = seg[-1]
    last = samples[-2:]
    mean = sum(np.sum(seg) * dt for seg, dt in last) / T
    ripple = max(seg.max() for seg, _ in last) - min(seg.min() for seg, _ in last)
    r = pwm_steady_state(duty, rc, L, U, f)
    assert float(r["mean_a"]) == pytest.approx(mean, rel=2e-3)
    assert float(r["ripple_pp_a"]) == pytest.approx(ripple, rel=1e-2)


def test_pwm_current_follows_the_coil_temperature_the_source_does_not():
    """§4.1.7's argument: at a fixed duty the bridge's mean current scales as 1 / R_c
    (116.21 / 90 and 116.21 / 160 of the nominal), the source's stays at 10 mA."""
    cases = {c["coil_resistance_ohm"]: c for c in driver_comparison()["cases"]}
    assert cases[90.0]["pwm_mean_ma"] == pytest.approx(10 * 116.21 / 90, rel=1e-9)
    assert cases[160.0]["pwm_mean_ma"] == pytest.approx(10 * 116.21 / 160, rel=1e-9)
    assert cases[90.0]["source_final_ma"] == pytest.approx(cases[160.0]["source_final_ma"],
                                                           rel=1e-6)


def test_compliance_limits_the_hot_coil_below_table_4_6():
    """At the rail the source holds at most U_max / (R + R_c + R_switch): a 2.5 V command
    (25 mA, Table 4.6) into the 160 Ohm coil settles at 4.5 / 260.5 A instead."""
    case = [c for c in driver_comparison()["cases"] if c["coil_resistance_ohm"] == 160.0][0]
    assert case["source_compliance_limit_ma"] == pytest.approx(1e3 * 4.5 / 260.5, rel=1e-12)
    t, i = current_source_response(160.0, 28e-3, u_in_v=2.5)
    assert float(i[-1, 0]) == pytest.approx(4.5 / 260.5, rel=1e-6)
