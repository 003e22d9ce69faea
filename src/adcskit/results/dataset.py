"""Results as an ``xarray.Dataset``: SI units in each variable's ``units`` attribute."""

import json

import numpy as np
import xarray as xr

COMPONENTS = {3: ("axis", ["x", "y", "z"]), 4: ("q_index", ["q1", "q2", "q3", "q4"])}


def make_dataset(prep, logs: dict, compile_s: float, wall_s: float, seeds=None) -> xr.Dataset:
    from adcskit.scenario import to_toml
    from adcskit.sim import LOG_SIGNALS

    dt = prep.scenario.simulation.log_interval_s
    time = np.arange(prep.n_log) * dt
    lead = ("run", "time") if seeds is not None else ("time",)
    data_vars = {}
    for name, arr in logs.items():
        unit, description = LOG_SIGNALS[name]
        if arr.ndim == len(lead):
            dims = lead
        elif name.startswith("wheel_"):
            dims = lead + ("wheel",)
        else:
            dims = lead + (COMPONENTS[arr.shape[-1]][0],)
        data_vars[name] = (dims, arr, {"units": unit, "long_name": description})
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
            "earth_orientation": _earth_orientation_note(prep.scenario.epoch_utc,
                                                         time[-1]),
        },
    )


def _earth_orientation_note(epoch_utc: str, duration_s: float) -> str:
    from adcskit.ephemeris.time import extrapolation_note, orientation_extrapolated

    if orientation_extrapolated(epoch_utc, duration_s):
        return extrapolation_note().removeprefix("epoch_utc: ")
    return "IERS Bulletin A (astropy-iers-data), interpolated"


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
