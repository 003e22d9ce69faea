"""Magnetometer chain of Gießelmann §4.2.2-4.2.3 against Tables 4.7-4.9."""

import numpy as np
import pytest

from adcskit.calculators.magnetometer import (
    GAUSS,
    MagnetometerChain,
    adc_code,
    bridge_output_v,
    lsb_v,
    magnetometer_performance,
    pi_error_v,
)

OFFSETS = {"sensor": 1.25e-3, "preamp": 0.2e-3, "pi": 5e-3, "i_to_u": -3e-3, "buffer": 1e-3,
           "adc": 0.5e-3}


def test_printed_figures():
    p = magnetometer_performance()
    # Table 4.7: bridge current min/typ/max (printed to 0.01 mA)
    assert abs(p["bridge_current_ma"]["at_max_resistance"] - 1.92) <= 0.005
    assert abs(p["bridge_current_ma"]["typical"] - 2.27) <= 0.005
    assert abs(p["bridge_current_ma"]["at_min_resistance"] - 3.13) <= 0.005
    assert abs(p["adc_lsb_uv"] - 38.15) <= 0.005  # §4.2.3
    assert abs(p["effective_sensitivity_mv_per_g"] - 828) <= 0.5  # Table 4.9
    assert abs(p["alpha_1"] + 331.2) <= 0.05 and abs(p["alpha_2"] - 7.33) <= 0.005  # Table 4.8
    assert p["resolution_nt"] == pytest.approx(5, rel=0.2)  # Table 4.9: "≈5 nT"
    assert p["range_g"] > 1.0  # Table 4.9: "> ±1 G"


def test_bridge_of_eq_4_36():
    assert bridge_output_v(2.5, 1100, 1100, 1100, 1100) == 0.0  # balanced (eq. 4.37)
    d = 1e-3
    assert bridge_output_v(2.5, 1100 * (1 - d), 1100 * (1 + d), 1100 * (1 + d),
                           1100 * (1 - d)) == pytest.approx(2.5 * d, rel=1e-12)


def test_stage_by_stage_chain_equals_the_closed_form_of_eq_4_47_and_4_49():
    c = MagnetometerChain()
    gain = c.a_buffer * c.a_i_to_u_ohm / c.s_bias_t_per_a
    u_offset = (-gain / c.s_sensor_v_per_t * (OFFSETS["sensor"] + OFFSETS["preamp"])
                + gain / (c.a_preamp * c.s_sensor_v_per_t) * OFFSETS["pi"]
                - c.a_buffer * (OFFSETS["i_to_u"] + OFFSETS["buffer"]) + OFFSETS["adc"])
    for b in (-0.4 * GAUSS, 0.0, 0.3 * GAUSS):
        for state in (1, -1):
            expected = (state * gain * b + u_offset) / lsb_v(c)
            assert adc_code(b, state, c, OFFSETS) == pytest.approx(expected, rel=1e-12,
                                                                  abs=1e-9)


def test_bias_current_zeroes_the_regulator_error():
    """I_bias of eq. 4.42 puts the PI error of eq. 4.40.a-d at zero."""
    c = MagnetometerChain()
    b = 0.35 * GAUSS
    for state in (1, -1):
        u_loop = OFFSETS["pi"] - c.a_preamp * (OFFSETS["sensor"] + OFFSETS["preamp"])
        i = state * b / c.s_bias_t_per_a + u_loop / (
            c.a_preamp * c.s_sensor_v_per_t * c.s_bias_t_per_a)
        assert abs(pi_error_v(b, i, state, c, OFFSETS)) < 1e-12
        assert abs(pi_error_v(b, i * 1.01, state, c, OFFSETS)) > 1e-4


def test_set_reset_separates_field_and_offset():
    """Eq. 4.38-4.39: the half-sum is the field-free code, the half-difference the field."""
    b = np.linspace(-1, 1, 5) * GAUSS
    c_set, c_reset = adc_code(b, 1, offsets_v=OFFSETS), adc_code(b, -1, offsets_v=OFFSETS)
    np.testing.assert_allclose((c_set + c_reset) / 2, adc_code(0.0, 1, offsets_v=OFFSETS))
    np.testing.assert_allclose((c_set - c_reset) / 2,
                               b / GAUSS * magnetometer_performance()["counts_per_gauss"])
