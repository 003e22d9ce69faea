"""The Compass-1 magnetometer's electronics chain (Gießelmann 2006, §4.2.2-4.2.3).

- Wheatstone bridge (eq. 4.36): dU = U_B [R2 / (R1 + R2) - R4 / (R3 + R4)]; four AMR elements
  of resistance R_e make a bridge of resistance R_e, so the bridge current is U_B / R_e
  (Table 4.7: 2.5 V over 800/1100/1300 Ohm gives 3.13/2.27/1.92 mA). A field B changes the
  elements by +-dR with dR / R_e = S_sensor B / U_B, so dU = S_sensor B.
- Offset-strap loop (eq. 4.40-4.43): the PI regulator drives the bias current until the
  bridge sees no field, I_bias = +-B_ext / S_bias + U_offset,loop / (A_preamp S_sensor S_bias)
  (eq. 4.42), with U_offset,loop = U_offset,PI - A_preamp (U_offset,sensor + U_offset,preamp)
  (eq. 4.43).
- Read-out (eq. 4.44-4.47): U_I-to-U = -A_I-to-U I_bias + U_offset,I-to-U,
  U_buffer = -A_buffer (U_I-to-U + U_offset,buffer), C_ADC = (U_buffer + U_offset,ADC) / U_LSB
  with U_LSB = U_range / (2^n - 1) (eq. 4.48).
- Set/reset: C_set and C_reset reverse the field term and keep the offset, so
  (C_set + C_reset) / 2 is the offset (eq. 4.38-4.39) and (C_set - C_reset) / 2 the field.

The overall gain is A_buffer A_I-to-U / S_bias (Table 4.9's effective sensitivity), the
resolution U_LSB over it, the range the ADC's half range over it; the offset factors are
alpha_1 = -A_buffer A_I-to-U / (S_sensor S_bias) and alpha_2 = -alpha_1 / A_preamp (eq. 4.49).
Units are SI inside (V, A, T, V/T, T/A); Table 4.8 prints S_sensor as 0.4 G/mV
(= 2.5 mV/G) and S_bias as 0.217 G/mA, Table 4.7 the offset field as 4.6 mA/G (S_bias =
1/4.6 G/mA = 0.2174 G/mA, the value that reproduces the printed 828 mV/G and -331.2).
"""

from dataclasses import dataclass

GAUSS = 1e-4  # T


@dataclass(frozen=True)
class MagnetometerChain:
    """Typical parameters of Tables 4.7-4.8 and the ADC of §4.2.3, in SI units."""

    bridge_voltage_v: float = 2.5
    element_resistance_ohm: tuple = (800.0, 1100.0, 1300.0)  # min, typ, max (Table 4.7)
    s_sensor_v_per_t: float = 2.5e-3 / GAUSS  # 0.4 G/mV = 2.5 mV/G (Table 4.8)
    s_bias_t_per_a: float = GAUSS / 4.6e-3  # offset field 4.6 mA/G (Table 4.7)
    a_preamp: float = 45.18  # mV/mV (Table 4.8)
    a_i_to_u_ohm: float = 120.0  # 120 mV/mA (Table 4.8)
    a_buffer: float = 1.5  # mV/mV (Table 4.8)
    adc_range_v: float = 2.5  # +-1.25 V about the 1.25 V set point
    adc_bits: int = 16


def bridge_output_v(u_bridge_v, r1, r2, r3, r4):
    """dU = U_B [R2 / (R1 + R2) - R4 / (R3 + R4)]  (Gießelmann 2006, eq. 4.36)."""
    return u_bridge_v * (r2 / (r1 + r2) - r4 / (r3 + r4))


def lsb_v(chain: MagnetometerChain = MagnetometerChain()):
    """U_LSB = U_range / (2^n - 1)  (eq. 4.48)."""
    return chain.adc_range_v / (2**chain.adc_bits - 1)


def adc_code(b_ext_t, state, chain: MagnetometerChain = MagnetometerChain(),
             offsets_v=None):
    """C_ADC through eq. 4.40-4.46 stage by stage; ``state`` +1 (set) or -1 (reset) is the
    sign of eq. 4.40.b/e; ``offsets_v`` maps sensor, preamp, pi, i_to_u, buffer, adc to their
    offset voltages (zero if absent). The PI regulator's equilibrium U_PI,error = 0 (eq. 4.41)
    fixes I_bias."""
    o = {"sensor": 0.0, "preamp": 0.0, "pi": 0.0, "i_to_u": 0.0, "buffer": 0.0, "adc": 0.0,
         **(offsets_v or {})}
    s = float(state)
    u_loop = o["pi"] - chain.a_preamp * (o["sensor"] + o["preamp"])  # eq. 4.43
    i_bias = (s * b_ext_t / chain.s_bias_t_per_a
              + u_loop / (chain.a_preamp * chain.s_sensor_v_per_t * chain.s_bias_t_per_a))
    u_i_to_u = -chain.a_i_to_u_ohm * i_bias + o["i_to_u"]  # eq. 4.44
    u_buffer = -chain.a_buffer * (u_i_to_u + o["buffer"])  # eq. 4.45
    return (u_buffer + o["adc"]) / lsb_v(chain)  # eq. 4.46


def pi_error_v(b_ext_t, i_bias_a, state, chain: MagnetometerChain = MagnetometerChain(),
               offsets_v=None):
    """U_PI,error of eq. 4.40.a-d evaluated directly (zero at the loop's equilibrium)."""
    o = {"sensor": 0.0, "preamp": 0.0, "pi": 0.0, **(offsets_v or {})}
    b_tot = state * chain.s_bias_t_per_a * i_bias_a - b_ext_t  # eq. 4.40.a, 4.40.e
    u_sensor = state * chain.s_sensor_v_per_t * b_tot + o["sensor"]  # eq. 4.40.b
    u_preamp = chain.a_preamp * (u_sensor + o["preamp"])  # eq. 4.40.c
    return o["pi"] - u_preamp  # eq. 4.40.d


def magnetometer_performance(chain: MagnetometerChain = MagnetometerChain()):
    """The figures of Tables 4.7 and 4.9 that follow from the chain's parameters."""
    gain_v_per_t = chain.a_buffer * chain.a_i_to_u_ohm / chain.s_bias_t_per_a
    lsb = lsb_v(chain)
    alpha_1 = -gain_v_per_t / chain.s_sensor_v_per_t
    return {
        "bridge_current_ma": {k: 1e3 * chain.bridge_voltage_v / r for k, r in
                              zip(("at_max_resistance", "typical", "at_min_resistance"),
                                  (chain.element_resistance_ohm[2],
                                   chain.element_resistance_ohm[1],
                                   chain.element_resistance_ohm[0]), strict=True)},
        "bridge_sensitivity_mv_per_g": 1e3 * chain.s_sensor_v_per_t * GAUSS,
        "adc_lsb_uv": 1e6 * lsb,
        "effective_sensitivity_mv_per_g": 1e3 * gain_v_per_t * GAUSS,
        "counts_per_gauss": gain_v_per_t * GAUSS / lsb,
        "resolution_nt": 1e9 * lsb / gain_v_per_t,
        "range_g": 0.5 * chain.adc_range_v / gain_v_per_t / GAUSS,
        "bias_current_per_gauss_ma": 1e3 * GAUSS / chain.s_bias_t_per_a,
        "alpha_1": alpha_1,
        "alpha_2": -alpha_1 / chain.a_preamp,
    }


__all__ = ["MagnetometerChain", "adc_code", "bridge_output_v", "lsb_v",
           "magnetometer_performance", "pi_error_v"]
