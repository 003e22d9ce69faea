"""Gravity-gradient stability of a nadir-pointing spacecraft (Gießelmann 2006, §2.6).

Inertias in the orbit-frame axes: roll I1 (along-track o1), pitch I2 (orbit normal o2),
yaw I3 (nadir o3). With sigma_1 = (I2 - I3)/I1, sigma_2 = (I1 - I3)/I2, sigma_3 = (I2 - I1)/I3
(eq. 2.39) the linearised motion is stable when (eq. 2.37, 2.41, 2.43)

    sigma_2 > 0 (pitch: I1 > I3),  sigma_1 sigma_3 > 0,  3 sigma_1 + sigma_1 sigma_3 + 1 > 0,
    3 sigma_1 + sigma_1 sigma_3 + 1 > 4 sqrt(sigma_1 sigma_3),  sigma_1 > sigma_3,

region A (Lagrange: I2 > I1 > I3) or B (DeBra-Delp: I1 > I3 > I2), Table 2.1. The pitch
libration frequency is w0 sqrt(3 sigma_2) (eq. 2.38); roll/yaw from the characteristic
equation of eq. 2.40: s^4 + w0^2 (1 + 3 sigma_1 + sigma_1 sigma_3) s^2 + 4 sigma_1 sigma_3 w0^4.
"""

import math

import numpy as np


def gg_stability(I_roll, I_pitch, I_yaw, mean_motion_rad_s):
    I1, I2, I3 = I_roll, I_pitch, I_yaw
    s1, s2, s3 = (I2 - I3) / I1, (I1 - I3) / I2, (I2 - I1) / I3
    p = 3 * s1 + s1 * s3 + 1
    conditions = {
        "pitch_2_37": s2 > 0,
        "beletsky_2_41a": s1 * s3 >= 0 and p > 4 * math.sqrt(max(s1 * s3, 0.0)),
        "beletsky_2_41b": s1 * s3 > 0,
        "beletsky_2_41c": p > 0,
        "sigma1_gt_sigma3_2_43": s1 > s3,
    }
    stable = all(conditions.values())
    region = "unstable"
    if stable:
        region = "A" if s1 > 0 and s3 > 0 else "B"
    w0 = mean_motion_rad_s
    roll_yaw = []
    disc = p * p - 16 * s1 * s3
    for sign in (1.0, -1.0):
        root = -0.5 * w0**2 * (p + sign * np.sqrt(complex(disc)))
        roll_yaw.append(np.sqrt(-root))  # s^2 = root -> s = +-i sqrt(-root)
    return {
        "sigma": [s1, s2, s3], "conditions": conditions, "stable": stable, "region": region,
        "pitch_frequency_rad_s": w0 * math.sqrt(3 * s2) if s2 > 0 else None,
        "roll_yaw_frequencies_rad_s": [float(abs(f)) if abs(f.imag) < 1e-15 * abs(f) else None
                                       for f in roll_yaw] if stable else None,
    }


def plot_sigma_plane(result, path, label="spacecraft"):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = np.linspace(-1, 1, 801)
    S1, S3 = np.meshgrid(s, s)
    p = 3 * S1 + S1 * S3 + 1
    prod = S1 * S3
    stable = (prod > 0) & (p > 4 * np.sqrt(np.maximum(prod, 0))) & (S1 > S3)
    fig, ax = plt.subplots(figsize=(6.5, 6), constrained_layout=True)
    ax.contourf(S1, S3, stable, levels=[0.5, 1.5], colors=["#9fd39f"])
    ax.axhline(0, color="k", lw=0.8)
    ax.axvline(0, color="k", lw=0.8)
    ax.plot(s, s, "k--", lw=0.8, label="sigma_1 = sigma_3")
    s1, _, s3 = result["sigma"]
    ax.plot([s1], [s3], "r*", ms=14, label=f"{label}: region {result['region']}")
    ax.text(0.45, 0.15, "A", fontsize=16)
    ax.text(-0.1, -0.6, "B", fontsize=16)
    ax.set_xlabel("sigma_1 = (I2 - I3) / I1  [-]")
    ax.set_ylabel("sigma_3 = (I2 - I1) / I3  [-]")
    ax.set_title("Gravity-gradient stability (green: stable; Giesselmann Fig. 2.3)")
    ax.legend(loc="upper left")
    fig.savefig(path, dpi=110)
    plt.close(fig)
