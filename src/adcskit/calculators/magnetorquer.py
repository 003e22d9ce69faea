"""Air-coil magnetorquer figures of Gießelmann (2006), §4.1.2-4.1.7.

R(T) = R_0 (1 + alpha T) (eq. 4.18-4.19, T in deg C, alpha = 3.9e-3 1/K for copper), the
current at the coil voltage I = U / R (eq. 4.17), the dipole m = N I A (eq. 4.11), the power
U^2 / R, the RL time constant tau = L / R(T) (eq. 4.31-4.32, Table 4.5: the largest from
L_max at the coldest, the smallest from L_min at the hottest, the mean of the two; our
R(T) puts them 1-2 % above the printed 320.37 and 160.71 us) and the driver's
resolution I_max N A / (2^bits - 1) (§4.1.7, §7.2.4). With R_0 = 116.21 Ohm, U = 4.5 V,
N = 400 and A = 5205 mm^2 this is Table 4.3; the wire geometry alone (N C_true sigma_0 / a_w
with d = 0.15 mm) gives R_0 = 99.5 Ohm, so the table's R_0 is taken as the design value.
"""

import math


def magnetorquer_table(temperatures_c=(-60.0, 0.0, 50.0, 100.0), r0_ohm=116.21,
                       alpha_per_k=3.9e-3, voltage_v=4.5, turns=400, area_m2=5205e-6,
                       inductance_h=(26.2e-3, 29.0e-3), driver_current_a=0.025,
                       driver_bits=16):
    rows = {}
    for T in temperatures_c:
        R = r0_ohm * (1 + alpha_per_k * T)
        i = voltage_v / R
        rows[f"{T:g}"] = {"resistance_ohm": R, "current_ma": 1e3 * i,
                          "dipole_mam2": 1e3 * turns * i * area_m2,
                          "power_mw": 1e3 * voltage_v**2 / R}
    R_max_t = r0_ohm * (1 + alpha_per_k * max(temperatures_c))
    R_min_t = r0_ohm * (1 + alpha_per_k * min(temperatures_c))
    L_min, L_max = inductance_h  # Table 4.4: 27.6 mH +- 5 %
    return {
        "temperatures": rows,
        "time_constant_us": {"max": 1e6 * L_max / R_min_t, "min": 1e6 * L_min / R_max_t,
                             "mean": 0.5e6 * (L_max / R_min_t + L_min / R_max_t)},
        "driver_resolution_am2": driver_current_a * turns * area_m2 / (2**driver_bits - 1),
        "turns_area_m2": turns * area_m2,
    }


def coil_design(turns=400, wire_diameter_mm=0.15, perimeter_mm=283.7, area_mm2=5205.0,
                density_g_mm3=8.93e-3, resistivity_ohm_mm=1.55e-5, voltage_v=4.5,
                power_w=0.25, mass_g=20.0, alpha_per_k=3.9e-3, t_max_c=100.0):
    """Air-coil design equations (Gießelmann 2006, eq. 4.15-4.24, copper of Table 4.2):
    mass M = N C a_w rho (4.15), R = N C sigma / a_w (4.18), the dipole available from a mass
    and power m = A/C sqrt(M P / (rho sigma)) (4.21) and the thinnest wire that keeps
    R <= U^2 / P at T_max: a_w,min = sqrt(M P sigma_max / rho) / U (4.24)."""
    a_w = math.pi / 4 * wire_diameter_mm**2
    sigma_max = resistivity_ohm_mm * (1 + alpha_per_k * t_max_c)
    return {
        "wire_area_mm2": a_w,
        "mass_g": turns * perimeter_mm * a_w * density_g_mm3,
        "resistance_geometry_ohm": turns * perimeter_mm * resistivity_ohm_mm / a_w,
        "dipole_from_mass_power_am2": area_mm2 * 1e-6 / (perimeter_mm * 1e-3) * math.sqrt(
            (mass_g * 1e-3) * power_w / (density_g_mm3 * 1e6 * resistivity_ohm_mm * 1e-3)),
        # g W Ohm mm / (g/mm^3) = V^2 mm^4: the root over U is in mm^2
        "min_wire_area_mm2": math.sqrt(mass_g * power_w * sigma_max / density_g_mm3) / voltage_v,
    }


__all__ = ["magnetorquer_table", "coil_design"]
