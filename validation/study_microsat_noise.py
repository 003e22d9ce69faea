"""microsat-alpha-z and table6-magnetometer-mean (Pareschi et al. 2024, §7, §11.2, Table 6):
the sensor statistics of Table 6 and the tracking error |alpha_z| ("peaks of 0.4 deg").

Table 6 gives E[phi] and sigma_phi of the angle between each sensor's measured and true unit
vectors (eq. 28). Their ratios sigma_phi / E[phi], 0.87 (Sun), 0.88 (magnetometer) and 0.76
(Earth), do not depend on the noise level; with independent Gaussian noise on the
components, phi is Rayleigh and the ratio is sqrt(4/pi - 1) = 0.52 whatever the level. What
the text leaves open, swept here:

- how the noise enters the three components: independently, or one sample shared by the
  three (Simulink's Band-Limited White Noise block with the scalar noise power and seed the
  text gives outputs one scalar per step, which a Sum block adds to every component);
- the magnetometer's level: N_p = NSD^2 with T_s = 1/30 s (§7.2 as printed: sigma =
  NSD sqrt(30 Hz) = 6.46 nT), a one-sided NSD over the Nyquist band (sigma = NSD sqrt(15 Hz)
  = 4.57 nT), or N_p read as the variance (1.18 nT);
- the Sun sensor's noise on the components of its unit vector ("in the same manner as the
  horizon sensor", §7.3), with sigma the accuracy as §7.1 takes it.

Part 1 evaluates each reading's Table 6 on the true vectors of microsat-mission's settled
second orbit (the noise added as the reading says, 20 draws per sample); part 2 runs the loop
for |alpha_z| under the readings that matter (``--loop``; about 2 minutes per run unloaded).

Run: ``python validation/study_microsat_noise.py [--loop]``.
"""

import math
import sys

import _study
import numpy as np

NAME = "microsat-noise"
BASE = "microsat-mission"
NSD_NT = 1.18
RATE_HZ = 30.0
TABLE_6 = {"magnetometer": (0.0089, 0.0078), "sun_sensor": (0.3124, 0.2720),
           "earth_sensor": (1.1301, 0.8544)}
TRUTH = {"magnetometer": ("b_body", None), "sun_sensor": ("sun_body", "sun_valid"),
         "earth_sensor": ("nadir_body", "nadir_valid")}
MAGNETOMETER_SIGMA_NT = {"N_p = NSD^2, T_s = 1/30 s (printed)": NSD_NT * math.sqrt(RATE_HZ),
                         "one-sided NSD over fs/2": NSD_NT * math.sqrt(RATE_HZ / 2),
                         "N_p read as the variance": NSD_NT}
ACCURACY_RAD = {"sun_sensor": math.radians(0.3), "earth_sensor": math.radians(1.0)}
DRAWS = 20


def true_vectors(ds) -> dict:
    """The true vectors of the settled second orbit, where each sensor is valid."""
    tracking = ds["time"].values >= ds["time"].values[-1] / 2
    out = {}
    for sensor, (truth, valid) in TRUTH.items():
        keep = tracking if valid is None else tracking & ds[valid].values.astype(bool)
        out[sensor] = ds[truth].values[keep]
    return out


def angles_deg(truth: np.ndarray, sigma: float, shared: bool, rng) -> np.ndarray:
    """phi of ``truth + noise`` against ``truth`` (unit vectors: renormalised) for DRAWS draws."""
    shape = (DRAWS, len(truth), 1 if shared else 3)
    measured = truth[None] + sigma * rng.standard_normal(shape)
    m = measured / np.linalg.norm(measured, axis=-1, keepdims=True)
    t = np.broadcast_to(truth / np.linalg.norm(truth, axis=-1, keepdims=True), m.shape)
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(m, t), axis=-1),
                                 np.sum(m * t, -1))).ravel()


def within(value: float, published: float) -> bool:
    return abs(value - published) <= 0.2 * published


def table6_rows(ds, seed: int = 0) -> list[dict]:
    vectors = true_vectors(ds)
    rng = np.random.default_rng(seed)
    rows = []
    for axes in ("independent", "shared"):
        for level, sigma_nt in MAGNETOMETER_SIGMA_NT.items():
            row = {"noise_axes": axes, "magnetometer_level": level,
                   "magnetometer_sigma_nt": sigma_nt}
            for sensor, vec in vectors.items():
                sigma = sigma_nt * 1e-9 if sensor == "magnetometer" else ACCURACY_RAD[sensor]
                phi = angles_deg(vec, sigma, axes == "shared", rng)
                mean_pub, sigma_pub = TABLE_6[sensor]
                row |= {f"{sensor}_mean_deg": float(phi.mean()),
                        f"{sensor}_sigma_deg": float(phi.std()),
                        f"{sensor}_pass": int(within(phi.mean(), mean_pub))
                        + int(within(phi.std(), sigma_pub))}
            # phi scales with the level (small angles): the levels that pass both rows
            m, s = row["magnetometer_mean_deg"], row["magnetometer_sigma_deg"]
            (mp, sp) = TABLE_6["magnetometer"]
            low = max(0.8 * mp / m, 0.8 * sp / s) * sigma_nt
            high = min(1.2 * mp / m, 1.2 * sp / s) * sigma_nt
            row["both_magnetometer_rows_pass_nt"] = (f"{low:.2f} to {high:.2f}" if low <= high
                                                     else "none")
            rows.append(row)
    return rows


LOOP_VARIANTS = [
    ("microsat-mission", "independent, 6.46 nT (the preset)", "microsat-mission", {}),
    ("shared, 6.46 nT", "shared (microsat-mission-shared-noise)",
     "microsat-mission-shared-noise", {}),
    ("shared, 4.57 nT", "shared, one-sided NSD", "microsat-mission-shared-noise",
     {"sensors": {"magnetometer": {"noise_sigma_nt": NSD_NT * math.sqrt(RATE_HZ / 2)}}}),
    ("no sensor noise", "bound: the noise's share", "microsat-mission",
     {"sensors": {"magnetometer": {"noise_sigma_nt": 0.0}, "sun": {"accuracy_deg": 0.0},
                  "horizon": {"accuracy_deg": 0.0}}}),
]


def alpha_measure(ds, sc) -> dict:
    from adcskit.calculators.sensor_accuracy import sensor_accuracy
    from adcskit.results.metrics import attitude_error

    tracking = ds["time"].values >= ds["time"].values[-1] / 2
    alpha = np.abs(np.degrees(attitude_error(ds, "nadir-x-orbit"))[tracking])
    stats = sensor_accuracy(ds.isel(time=np.flatnonzero(tracking)))
    return {"alpha_x_deg": float(alpha[:, 0].max()), "alpha_y_deg": float(alpha[:, 1].max()),
            "alpha_z_deg": float(alpha[:, 2].max()),
            **{f"{k}_{q}": v[f"{q}_deg"] for k, v in stats.items() for q in ("mean", "sigma")}}


def plot(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    for ax, sensor in zip(axes, TABLE_6, strict=True):
        mp, sp = TABLE_6[sensor]
        ax.add_patch(plt.Rectangle((0.8 * mp, 0.8 * sp), 0.4 * mp, 0.4 * sp, color="C2",
                                   alpha=0.2, label="Table 6 ±20 %"))
        for r in rows:
            ax.scatter(r[f"{sensor}_mean_deg"], r[f"{sensor}_sigma_deg"],
                       marker="o" if r["noise_axes"] == "shared" else "x",
                       label=f"{r['noise_axes']}, {r['magnetometer_sigma_nt']:.2f} nT")
        ax.scatter(mp, sp, marker="*", s=150, color="k", label="Table 6")
        ax.set_title(sensor.replace("_", " "))
        ax.set_xlabel("E[phi] [deg]")
        ax.set_ylabel("sigma_phi [deg]")
    axes[2].legend(fontsize=6, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.tight_layout()
    return fig


def main(loop: bool):
    from adcskit import run

    rows = table6_rows(run(BASE))
    _study.publish(NAME, rows, plot)
    if loop:
        loop_rows = _study.sweep(LOOP_VARIANTS, alpha_measure)
        _study.write_csv(NAME + "-loop", loop_rows)
        _study.print_table(loop_rows)


if __name__ == "__main__":
    main("--loop" in sys.argv[1:])
