"""adcskit against Basilisk on one three-axis pointing case, side by side.

The case of ``basilisk_pointing.py``: a 3U CubeSat (I = diag(0.033, 0.034, 0.007) kg m^2) on
three orthogonal wheels (J = 1e-5 kg m^2, 2 mN m, 6000 rpm, no friction), 20 deg about
(1, 2, 3)/sqrt 14 off an inertial target at rest, RK4 at 0.1 s, flight software at 0.5 s,
rotational dynamics only. Basilisk: ReactionWheelStateEffector, inertial3D, attTrackingError,
mrpFeedback (K = 0.8 mN m, P = 5 mN m s) and rwMotorTorque. adcskit: ``fsw.controller =
"pointing"``, inertial guidance, Kp = K / 2 and Kd = P, gyroscopic compensation on both sides.
The two proportional terms differ by the attitude parameters: sigma = q_v / (1 + q4), so
K sigma / ((K / 2) q_v) = 2 / (1 + cos(theta / 2)), 1.0077 at 20 deg and 1 as theta -> 0.

    .venv/bin/python benchmarks/pointing_vs_basilisk.py --bsk-python /path/to/bsk-venv/bin/python

Prints the largest difference of the two attitude-error histories and writes
benchmarks/results/pointing_vs_basilisk.json and docs/img/pointing-vs-basilisk.png.
"""

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
K_MRP, P_RATE = 0.0008, 0.005
AXIS = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
ANGLE_DEG = 20.0


def scenario_dict() -> dict:
    half = np.radians(ANGLE_DEG) / 2
    return {
        "name": "pointing-vs-basilisk", "epoch_utc": "2025-03-21T00:00:00Z",
        "spacecraft": {"inertia_kg_m2": [0.033, 0.034, 0.007]},
        "orbit": {"model": "kepler", "semi_major_axis_km": 6898.137, "eccentricity": 0.0,
                  "inclination_deg": 97.45, "raan_deg": 0.0, "arg_perigee_deg": 0.0,
                  "true_anomaly_deg": 0.0},
        "environment": {"gravity_gradient": False},
        "initial": {"q_bn": [*(AXIS * np.sin(half)).tolist(), float(np.cos(half))]},
        "simulation": {"step_s": 0.1, "duration_s": 300.0, "log_interval_s": 1.0},
        "fsw": {"controller": "pointing", "period_s": 0.5,
                "pointing": {"kp_nm": K_MRP / 2, "kd_nm_s": P_RATE, "friction_compensation": False,
                             "guidance": {"target": "inertial"}}},
        "actuators": {"wheels": {"layout": "orthogonal", "rotor_inertia_kg_m2": 1e-5,
                                 "max_speed_rpm": 6000.0, "max_torque_nm": 0.002}},
    }


def basilisk(python: str) -> dict:
    out = subprocess.run([python, str(HERE / "basilisk_pointing.py")], capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def adcskit() -> dict:
    from adcskit.scenario import scenario_from_dict
    from adcskit.simulate import run

    ds = run(scenario_from_dict(scenario_dict()))
    return {"time_s": ds["time"].values.tolist(),
            "attitude_error_deg": ds["attitude_error_deg"].values.tolist(),
            "wheel_speed_rad_s": ds["wheel_speed"].values.tolist()}


def plot(a, b, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True, constrained_layout=True)
    ax1.semilogy(b["time_s"], np.maximum(b["attitude_error_deg"], 1e-6), "k-", lw=2.5,
                 alpha=0.4, label="Basilisk 2.12.1 (mrpFeedback, RW effector)")
    ax1.semilogy(a["time_s"], np.maximum(a["attitude_error_deg"], 1e-6), "tab:red", lw=1,
                 label="adcskit (quaternion feedback)")
    ax1.set_ylabel("attitude error [deg]")
    ax1.set_title("20 deg to an inertial target on three wheels: adcskit and Basilisk")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)
    sb = np.asarray(b["wheel_speed_rad_s"]) * 60 / (2 * np.pi)
    sa = np.asarray(a["wheel_speed_rad_s"]) * 60 / (2 * np.pi)
    for k in range(3):
        ax2.plot(b["speed_time_s"], sb[:, k], "k-", lw=2.5, alpha=0.4,
                 label="Basilisk" if k == 0 else None)
        ax2.plot(a["time_s"], sa[:, k], lw=1, label=f"adcskit wheel {k + 1}")
    ax2.set_ylabel("wheel speed [rpm]")
    ax2.set_xlabel("time [s]")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bsk-python", default=str(HERE / ".bsk-venv" / "bin" / "python"))
    args = ap.parse_args()
    b, a = basilisk(args.bsk_python), adcskit()
    n = min(len(a["time_s"]), len(b["time_s"]))
    ea, eb = np.asarray(a["attitude_error_deg"][:n]), np.asarray(b["attitude_error_deg"][:n])
    sa = np.asarray(a["wheel_speed_rad_s"])[:n]
    sb = np.asarray(b["wheel_speed_rad_s"])[:n]
    result = {"max_error_difference_deg": float(np.abs(ea - eb).max()),
              "max_error_difference_of_initial": float(np.abs(ea - eb).max() / ANGLE_DEG),
              "error_at_60s_deg": {"adcskit": float(ea[60]), "basilisk": float(eb[60])},
              "max_wheel_speed_difference_rpm": float(np.abs(sa - sb).max() * 60 / (2 * np.pi)),
              "peak_wheel_speed_rpm": float(np.abs(sb).max() * 60 / (2 * np.pi))}
    print(json.dumps(result, indent=1))
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "pointing_vs_basilisk.json").write_text(json.dumps(result, indent=1)
                                                                + "\n")
    plot(a, b, HERE.parent / "docs" / "img" / "pointing-vs-basilisk.png")


if __name__ == "__main__":
    sys.exit(main())
