"""Quaternion-feedback PD gains from a natural frequency and damping ratio.

Kp = 2 wn^2 I and Kd = 2 zeta wn I make a small error about a principal axis (q_E,i = theta/2)
obey theta'' + 2 zeta wn theta' + wn^2 theta = 0 (see ``adcskit.fsw.pointing``). Its step
figures (Ogata, Modern Control Engineering, the standard second-order system):

- settle time to 2 % of the initial error, from the envelope e^(-zeta wn t) / sqrt(1 - zeta^2)
  of the response from rest: t_s = -ln(0.02 sqrt(1 - zeta^2)) / (zeta wn) for zeta < 1
  (about 4 / (zeta wn)); for zeta >= 1 the slower real pole s = -wn (zeta - sqrt(zeta^2 - 1))
  sets t_s = -ln(0.02) / |s| (an upper bound);
- overshoot exp(-pi zeta / sqrt(1 - zeta^2)) for zeta < 1, none otherwise;
- the torque a small error theta asks for about axis i: Kp_ii theta / 2.
"""

import math

import numpy as np


def modal_gains(inertia, wn: float, zeta: float):
    """(Kp, Kd) 3x3 = (2 wn^2 I, 2 zeta wn I) of the inertia I (3x3 or its diagonal)."""
    I = np.asarray(inertia, float)
    I = np.diag(I) if I.ndim == 1 else I
    return 2 * wn**2 * I, 2 * zeta * wn * I


def pd_gains(inertia, wn: float, zeta: float, wheel_max_torque_nm: float | None = None) -> dict:
    """Kp, Kd (3x3) and the response figures of the module docstring; with the wheels' torque
    limit, the error beyond which the proportional torque saturates about each axis."""
    kp, kd = modal_gains(inertia, wn, zeta)
    if zeta < 1:
        settle = -math.log(0.02 * math.sqrt(1 - zeta**2)) / (zeta * wn)
        overshoot = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    else:
        settle = -math.log(0.02) / (wn * (zeta - math.sqrt(zeta**2 - 1)))
        overshoot = 0.0
    out = {"natural_frequency_rad_s": wn, "damping_ratio": zeta, "kp_nm": kp.tolist(),
           "kd_nm_s": kd.tolist(), "settle_time_2pct_s": settle, "overshoot_pct": 100 * overshoot,
           "torque_per_deg_nm": (np.diag(kp) * math.radians(1.0) / 2).tolist()}
    if wheel_max_torque_nm is not None:
        # Kp_ii sin(theta/2) = tau_max; None where Kp_ii <= tau_max: it never saturates
        ratio = wheel_max_torque_nm / np.diag(kp)
        out["saturation_error_deg"] = [math.degrees(2 * math.asin(r)) if r < 1 else None
                                       for r in ratio]
    return out
