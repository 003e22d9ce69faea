"""The magnetorquer coil driver of Gießelmann (2006), §4.1.5-4.1.7: the programmable current
source that Compass-1 flies against the PWM H-bridge it replaced.

Coil: a first-order RL load, H_c = 1 / (1 + j omega L / R_c), tau_c = L / R_c(T)
(eq. 4.31-4.32).

Current source (Fig. 4.8): an operational amplifier compares U_in with the voltage R i across
the set-up resistor and drives the coil in series with R; in steady state I_out = U_in / R
(eq. 4.33), whatever the coil's resistance. Dynamic model used here (the thesis gives the
circuit only as a SPICE result, Fig. 4.9): the amplifier is an integrator of gain-bandwidth
product GBW, dv/dt = 2 pi GBW (U_in - R i), its output held within [0, U_max] (the rails;
U_max = 4.5 V, the coil voltage Table 4.3 implies: 38.72 mA x 116.21 Ohm), and
L di/dt = v - (R + R_c + R_switch) i with the 0.5 Ohm SPDT switch of §4.1.7. Without the
rails this is the second-order loop
L i'' + (R + R_c + R_switch) i' + 2 pi GBW R i = 2 pi GBW U_in: omega_n^2 = 2 pi GBW R / L,
zeta omega_n = (R + R_c + R_switch) / (2 L), lightly damped, its envelope (and so its
settling, ln(50) / (zeta omega_n) for 2 %) independent of the GBW. With the rails the first
rise is rail-limited and the ringing starts small, so the settling is shorter and does
depend on the GBW (the thesis does not name its amplifier; 1 MHz is assumed).

PWM H-bridge (Fig. 4.7): the coil sees U for a fraction D of each period T_pwm and is
shorted for the rest; in periodic steady state the mean current is D U / R_c (it follows the
coil's temperature) and the ripple peak to peak is
(U / R_c) (1 - e^(-D T / tau)) (1 - e^(-(1 - D) T / tau)) / (1 - e^(-T / tau)).

Table 4.6: I_max = U_DAC,max / R, m_max = N A I_max, and the resolutions I_max / (2^n - 1) and
N A I_max / (2^n - 1).
"""

import math

import numpy as np

COIL_TURNS_AREA_M2 = 400 * 5205e-6  # N A of Table 4.3


def current_source_response(coil_resistance_ohm, inductance_h, u_in_v=1.0, r_set_ohm=100.0,
                            gbw_hz=1e6, u_max_v=4.5, r_switch_ohm=0.5, duration_s=5e-3,
                            dt_s=None, u_min_v=0.0):
    """Step response of the current source (model in the module docstring) for arrays of
    coil resistances and inductances (broadcast together): (t (n,), i (n, cases)) [s, A].
    Fixed-step RK4; the amplifier output is held within its rails [u_min_v, u_max_v] (single
    supply: u_min_v = 0) in every stage and after every step."""
    rc, L = (np.atleast_1d(np.asarray(x, float)) for x in
             np.broadcast_arrays(coil_resistance_ohm, inductance_h))
    w_t = 2 * math.pi * gbw_hz
    r_loop = r_set_ohm + rc + r_switch_ohm
    if dt_s is None:  # 100 steps per period of the fastest loop's natural frequency
        dt_s = 2 * math.pi / np.sqrt(w_t * r_set_ohm / L.min()) / 100
    n = int(math.ceil(duration_s / dt_s))

    def rate(i, v):  # the output held at a rail while the error pushes it outward
        dv = w_t * (u_in_v - r_set_ohm * i)
        dv = np.where(((v >= u_max_v) & (dv > 0)) | ((v <= u_min_v) & (dv < 0)), 0.0, dv)
        return (np.clip(v, u_min_v, u_max_v) - r_loop * i) / L, dv

    i, v = np.zeros_like(rc), np.zeros_like(rc)
    out = np.empty((n + 1, rc.size))
    out[0] = i
    for k in range(n):
        k1 = rate(i, v)
        k2 = rate(i + 0.5 * dt_s * k1[0], v + 0.5 * dt_s * k1[1])
        k3 = rate(i + 0.5 * dt_s * k2[0], v + 0.5 * dt_s * k2[1])
        k4 = rate(i + dt_s * k3[0], v + dt_s * k3[1])
        i = i + dt_s / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v = np.clip(v + dt_s / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]), u_min_v, u_max_v)
        out[k + 1] = i
    return dt_s * np.arange(n + 1), out


def settling_time_s(t, i, target_a, band=0.02):
    """Last time the current is outside target +- band * target (the 2 % criterion); inf if
    it is still outside at the end."""
    outside = np.abs(i - target_a) > band * abs(target_a)
    last = np.where(outside.any(0), outside.shape[0] - 1 - np.argmax(outside[::-1], 0), -1)
    return np.where(last == outside.shape[0] - 1, np.inf,
                    np.where(last < 0, 0.0, t[np.minimum(last + 1, len(t) - 1)]))


def linear_loop(coil_resistance_ohm, inductance_h, r_set_ohm=100.0, gbw_hz=1e6,
                r_switch_ohm=0.5):
    """Natural frequency, damping and decay rate of the linearised current-source loop:
    omega_n^2 = 2 pi GBW R / L, zeta omega_n = (R + R_c + R_switch) / (2 L)."""
    w_n = np.sqrt(2 * math.pi * gbw_hz * r_set_ohm / np.asarray(inductance_h))
    decay = (r_set_ohm + np.asarray(coil_resistance_ohm) + r_switch_ohm) / (
        2 * np.asarray(inductance_h))
    return {"natural_frequency_rad_s": w_n, "damping_ratio": decay / w_n,
            "decay_rate_1_s": decay, "envelope_settling_s": math.log(50) / decay}


def pwm_steady_state(duty, coil_resistance_ohm, inductance_h, u_v=4.5, f_pwm_hz=80e3):
    """Mean current D U / R_c and peak-to-peak ripple of the PWM-driven RL coil in periodic
    steady state (module docstring) [A]."""
    rc = np.asarray(coil_resistance_ohm, float)
    tau = np.asarray(inductance_h) / rc
    T = 1.0 / f_pwm_hz
    ripple = (u_v / rc) * (1 - np.exp(-duty * T / tau)) * (1 - np.exp(-(1 - duty) * T / tau)) / (
        1 - np.exp(-T / tau))
    return {"mean_a": duty * u_v / rc, "ripple_pp_a": ripple, "time_constant_s": tau}


def driver_table(r_set_ohm=100.0, dac_max_v=2.5, dac_bits=16,
                 turns_area_m2=COIL_TURNS_AREA_M2):
    """Table 4.6: I_max = U_DAC,max / R (eq. 4.33), m_max = N A I_max, resolutions."""
    i_max = dac_max_v / r_set_ohm
    steps = 2**dac_bits - 1
    return {"max_current_ma": 1e3 * i_max, "max_dipole_mam2": 1e3 * turns_area_m2 * i_max,
            "current_resolution_ua": 1e6 * i_max / steps,
            "dipole_resolution_uam2": 1e6 * turns_area_m2 * i_max / steps}


def driver_comparison(coil_resistances_ohm=(90.0, 116.21, 160.0),
                      inductances_h=(26e-3, 30e-3), u_in_v=1.0, r_set_ohm=100.0,
                      gbw_hz=1e6, u_max_v=4.5, f_pwm_hz=80e3, nominal_resistance_ohm=116.21):
    """§4.1.7's sweep: the current source's settling (2 % band) and settled current for every
    (R_c, L), beside a PWM bridge whose duty cycle gives the same current at the nominal
    (0 deg C) resistance. The source's compliance limit U_max / (R + R_c + R_switch) is the
    largest current it can hold in that coil."""
    rc, L = (a.ravel() for a in np.meshgrid(coil_resistances_ohm, inductances_h,
                                            indexing="ij"))
    t, i = current_source_response(rc, L, u_in_v, r_set_ohm, gbw_hz, u_max_v)
    target = u_in_v / r_set_ohm
    settle = settling_time_s(t, i, target)
    duty = target * nominal_resistance_ohm / u_max_v
    pwm = pwm_steady_state(duty, rc, L, u_max_v, f_pwm_hz)
    cases = [{"coil_resistance_ohm": float(r), "inductance_mh": 1e3 * float(ll),
              "source_settling_ms": 1e3 * float(s), "source_final_ma": 1e3 * float(i[-1, k]),
              "pwm_mean_ma": 1e3 * float(pwm["mean_a"][k]),
              "pwm_ripple_pp_ma": 1e3 * float(pwm["ripple_pp_a"][k]),
              "coil_time_constant_us": 1e6 * float(ll / r),
              "source_compliance_limit_ma": 1e3 * u_max_v / (r_set_ohm + float(r) + 0.5)}
             for k, (r, ll, s) in enumerate(zip(rc, L, settle, strict=True))]
    return {"target_ma": 1e3 * target, "pwm_duty": duty,
            "max_source_settling_ms": 1e3 * float(np.max(settle)),
            "min_source_settling_ms": 1e3 * float(np.min(settle)),
            "max_source_final_error_ma": 1e3 * float(np.max(np.abs(i[-1] - target))),
            "max_envelope_settling_without_rails_ms": 1e3 * float(np.max(
                linear_loop(rc, L, r_set_ohm, gbw_hz)["envelope_settling_s"])),
            "cases": cases, "table_4_6": driver_table(r_set_ohm)}




def plot_step_responses(path, coil_resistances_ohm=(90.0, 116.21, 160.0),
                        inductances_h=(26e-3, 30e-3), u_in_v=1.0, r_set_ohm=100.0,
                        gbw_hz=1e6, u_max_v=4.5, duration_s=2.5e-3):
    """The current source's step responses over the sweep (the analogue of Fig. 4.9)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rc, L = (a.ravel() for a in np.meshgrid(coil_resistances_ohm, inductances_h,
                                            indexing="ij"))
    t, i = current_source_response(rc, L, u_in_v, r_set_ohm, gbw_hz, u_max_v,
                                   duration_s=duration_s)
    fig, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
    for k in range(rc.size):
        ax.plot(1e3 * t, 1e3 * i[:, k], lw=1, label=f"R_c = {rc[k]:g} Ohm, L = {1e3 * L[k]:g} mH")
    target = 1e3 * u_in_v / r_set_ohm
    ax.axhspan(0.98 * target, 1.02 * target, color="0.85", label="+-2 % of U_in / R")
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("coil current [mA]")
    ax.set_title(f"Current source step, U_in = {u_in_v:g} V, R = {r_set_ohm:g} Ohm, "
                 f"GBW {gbw_hz / 1e6:g} MHz (cf. Giesselmann Fig. 4.9)")
    ax.legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)


__all__ = ["current_source_response", "driver_comparison", "driver_table", "linear_loop",
           "plot_step_responses", "pwm_steady_state", "settling_time_s"]
