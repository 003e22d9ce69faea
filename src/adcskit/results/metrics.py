"""Scalar metrics of a run."""

import numpy as np
import xarray as xr

from adcskit.sim import DISTURBANCES


def settling_time(time_s: np.ndarray, value: np.ndarray, threshold: float):
    """First time after which ``value`` stays below ``threshold``; None if it ends above."""
    above = np.nonzero(value >= threshold)[0]
    if above.size == 0:
        return float(time_s[0])
    if above[-1] == len(value) - 1:
        return None
    return float(time_s[above[-1] + 1])


def body_rate_norm(ds: xr.Dataset) -> xr.DataArray:
    return np.sqrt((ds["w_bn_body"] ** 2).sum("axis"))


def summary(ds: xr.Dataset, detumble_threshold_rad_s: float) -> dict:
    rate = body_rate_norm(ds).values
    return {
        "scenario": ds.attrs["scenario"],
        "detumble_time_s": settling_time(ds["time"].values, rate, detumble_threshold_rad_s),
        "detumble_threshold_rad_s": detumble_threshold_rad_s,
        "final_body_rate_rad_s": float(rate[-1]),
        "dipole_max_am2": float(np.abs(ds["m_cmd"]).max()),
        "disturbance_max_nm": {
            name: float(np.sqrt((ds[f"torque_{name}"] ** 2).sum("axis")).max())
            for name in DISTURBANCES if f"torque_{name}" in ds},
        "wall_time_s": float(ds.attrs["wall_time_s"]),
        "compile_time_s": float(ds.attrs["compile_time_s"]),
        "integration_steps": int(ds.attrs["integration_steps"]),
    }
