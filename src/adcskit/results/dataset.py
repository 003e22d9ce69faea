"""Results as an ``xarray.Dataset``: SI units in each variable's ``units`` attribute."""

import contextlib
import errno
import json
import os
import shutil
import tempfile
from pathlib import Path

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
        },
    )


class OutputError(OSError):
    """An output folder or file that cannot be written; the message is one line."""


def check_output_dir(out) -> Path:
    """``out`` as a writable folder (created if missing), checked before any work starts."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {str(out)!r}: not a folder; expected a folder or a new path")
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".probe-", dir=out)
        try:
            os.write(fd, b"x")
        finally:
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"--out {str(out)!r}: cannot write there ({exc.strerror})") from None
    return out


def check_free_space(out, need_bytes: float) -> None:
    free = shutil.disk_usage(out).free
    if free < need_bytes:
        raise OutputError(f"--out {str(out)!r}: {free / 2**20:.3g} MiB free; expected at least "
                          f"{need_bytes / 2**20:.3g} MiB for the results")


@contextlib.contextmanager
def atomic_path(path):
    """A fresh temporary file beside ``path`` (created exclusively, so a planted link is never
    followed), renamed onto ``path`` on success and removed on failure. A full disk becomes
    a one-line ``OutputError``."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".part{path.suffix}",
                               dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would outlive the rename
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
            raise OutputError(f"{path}: no space left on the device") from None
        raise


def _umask() -> int:
    mask = os.umask(0o22)
    os.umask(mask)
    return mask


def write_netcdf(ds: xr.Dataset, path) -> None:
    """Write atomically: to a temporary file beside the target, then rename."""
    check_free_space(Path(path).parent, 1.2 * ds.nbytes + (1 << 20))
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf", invalid_netcdf=False)


def finite_json(obj):
    """``obj`` with every NaN or Inf replaced by None (null): JSON has no such numbers."""
    if isinstance(obj, dict):
        return {k: finite_json(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite_json(v) for v in obj]
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def write_json(obj, path) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(finite_json(obj), indent=2, allow_nan=False) + "\n")
