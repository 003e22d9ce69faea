"""Sensor angular accuracy by simulation (Pareschi et al. 2024, §8, eq. 28, Table 6).

Run a scenario (in tracking, so that the horizon sensor sees the Earth), take for each sensor
the angle phi between the measured unit vector and the true one at every logged sample where
the sensor is valid, and report E[phi] and sigma_phi (eq. 28). Weights proportional to
1 / sigma^2, normalised to sum 1, are suggested (the document's Table 7 chose 0.80/0.15/0.05).
"""

import numpy as np


def _angles_deg(measured, truth):
    m = measured / np.linalg.norm(measured, axis=-1, keepdims=True)
    t = truth / np.linalg.norm(truth, axis=-1, keepdims=True)
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(m, t), axis=-1), np.sum(m * t, -1)))


def sensor_accuracy(ds):
    pairs = {"magnetometer": ("b_meas", "b_body", None), "sun_sensor": ("sun_meas", "sun_body",
                                                                       "sun_valid"),
             "earth_sensor": ("nadir_meas", "nadir_body", "nadir_valid")}
    out = {}
    for name, (meas, truth, valid) in pairs.items():
        if meas not in ds or truth not in ds:
            continue
        mask = np.ones(ds.sizes["time"], bool) if valid is None else ds[valid].values.astype(bool)
        mask &= np.linalg.norm(ds[meas].values, axis=-1) > 0
        phi = _angles_deg(ds[meas].values[mask], ds[truth].values[mask])
        out[name] = {"mean_deg": float(phi.mean()), "sigma_deg": float(phi.std()),
                     "samples": int(mask.sum())}
    inv = {k: 1 / max(v["sigma_deg"], 1e-12) ** 2 for k, v in out.items()}
    total = sum(inv.values())
    for k in out:
        out[k]["suggested_weight"] = inv[k] / total
    return out
