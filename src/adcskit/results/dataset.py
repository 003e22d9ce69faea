"""Results as an ``xarray.Dataset``: SI units in each variable's ``units`` attribute."""

import json

import numpy as np
import xarray as xr

from adcskit.results.knowledge import attitude_error_rad
from adcskit.scenario import to_toml

COMPONENTS = {3: ("axis", ["x", "y", "z"]), 4: ("q_index", ["q1", "q2", "q3", "q4"])}


def make_dataset(prep, logs: dict, compile_s: float, wall_s: float, seeds=None) -> xr.Dataset:
    dt = prep.scenario.simulation.log_interval_s
    time = np.arange(prep.n_log) * dt
    lead = ("run", "time") if seeds is not None else ("time",)
    if "sigma_att_deg" in logs and "q_est" in logs:  # an estimator's knowledge error
        logs = {**logs, "att_error_est_deg": np.degrees(
            attitude_error_rad(logs["q_bn"], logs["q_est"]))}
    data_vars = {}
    for name, arr in logs.items():
        signal, extra = prep.signals.get(name, (None, {}))
        attrs = ({"long_name": f"{name} (controller output)"} if signal is None else
                 {"units": signal.unit, "long_name": signal.description, **extra})
        if arr.ndim == len(lead):
            dims = lead
        elif arr.shape[-2:] == (6, 6):  # an error-state covariance
            dims = lead + ("error_state", "error_state_col")
        elif name.startswith("wheel_"):
            dims = lead + ("wheel",)
        else:
            dims = lead + (COMPONENTS[arr.shape[-1]][0],)
        data_vars[name] = (dims, arr, attrs)
    coords = {"time": ("time", time, {"units": "s", "long_name": "time since epoch"}),
              "axis": COMPONENTS[3][1], "q_index": COMPONENTS[4][1]}
    if seeds is not None:
        coords["seed"] = ("run", np.asarray(seeds))
    return xr.Dataset(
        data_vars, coords=coords,
        attrs={
            "scenario": prep.scenario.name,
            "scenario_toml": to_toml(prep.scenario),
            "epoch_utc": prep.scenario.epoch_utc,
            "compile_time_s": compile_s,
            "wall_time_s": wall_s,
            "integration_steps": round((prep.n_log - 1) * dt / prep.scenario.simulation.step_s),
            "conventions": "quaternion scalar-last of A_BN; ECI = GCRS; SI units",
        },
    )


def write_netcdf(ds: xr.Dataset, path) -> None:
    """Write atomically: to a temporary file beside the target, then rename."""
    from pathlib import Path

    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    ds.to_netcdf(tmp, engine="h5netcdf", invalid_netcdf=False)
    tmp.replace(path)


def write_json(obj, path) -> None:
    from pathlib import Path

    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(json.dumps(obj, indent=2) + "\n")
    tmp.replace(path)
