"""Monte Carlo campaigns: chunks of runs under ``jax.vmap``, locally or on a Dask cluster.

Run ``i`` of a campaign has the seed ``simulation.seed + i``: its dispersions and its noise
come from that seed alone, so it is the single run ``adcskit run SCENARIO --seed S``. A chunk
is the runs ``[k K, (k + 1) K)``; it is computed by ``simulate_chunk`` wherever the executor
puts it and written by this process to ``DIR/chunks/chunk-K.nc`` (temporary file, then
rename). After each chunk ``DIR/campaign.nc`` is assembled anew from the finished chunks, again
atomically, so a crash loses at most the chunks in flight and ``--resume`` computes only the
missing ones.
"""

import json
import math
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import xarray as xr

from adcskit.results.dataset import write_json, write_netcdf

HISTORY_POINTS = 200


def flat_metrics(summary: dict) -> dict[str, float]:
    """The numeric metrics of one run's summary as flat names (lists get _x/_y/_z or _k)."""
    skip = {"scenario", "seed", "wall_time_s", "compile_time_s", "integration_steps",
            "detumble_threshold_rad_s", "settled_window_s", "target_frame", "total_time_s",
            "diverged"}
    out: dict[str, float] = {}

    def put(name, value):
        if isinstance(value, dict):
            for k, v in value.items():
                put(f"{name}_{k}", v)
        elif isinstance(value, list):
            if value and isinstance(value[0], dict):  # mode switches: the first one
                out[f"{name.removesuffix('_times_s')}_first_s"] = float(value[0]["time_s"])
                return
            labels = "xyz" if len(value) == 3 else [str(k + 1) for k in range(len(value))]
            for label, v in zip(labels, value, strict=True):
                out[f"{name}_{label}"] = float(v)
        elif value is None:
            out[name] = math.nan
        else:
            out[name] = float(value)

    for key, value in summary.items():
        if key not in skip:
            put(key, value)
    if "mode_switch_times_s" in summary and not summary["mode_switch_times_s"]:
        out["mode_switch_first_s"] = math.nan
    return out


def simulate_chunk(scenario_toml: str, seeds: list[int]) -> xr.Dataset:
    """Per-run metrics and decimated histories of ``seeds`` (one vmap batch)."""
    import tomllib

    from adcskit.results.metrics import BORESIGHTS, nadir_error_deg, summary, target_frame
    from adcskit.scenario import scenario_from_dict
    from adcskit.sim import run_batch

    base = scenario_from_dict(tomllib.loads(scenario_toml))
    t0 = time.perf_counter()
    ds = run_batch(base, seeds)
    n_time = ds.sizes["time"]
    stride = max(1, math.ceil(n_time / HISTORY_POINTS))
    frame = target_frame(base)
    rows, failed, rate_hist, nadir_hist = [], [], [], []
    for k, seed in enumerate(seeds):
        one = ds.isel(run=k)
        finite = all(bool(np.isfinite(one[v].values).all()) for v in ("w_bn_body", "q_bn"))
        failed.append(not finite)
        rate = np.linalg.norm(one["w_bn_body"].values, axis=1)
        rate_hist.append(rate[::stride])
        if frame != "none":
            nadir = nadir_error_deg(one, base.metrics.boresight_body or BORESIGHTS[frame])
            nadir_hist.append(nadir[::stride])
        if finite:
            # the metrics read only the scenario's [metrics], controller and seed
            run_k = base.model_copy(update={"simulation": base.simulation.model_copy(
                update={"seed": seed})})
            rows.append(flat_metrics(summary(one, run_k)))
        else:
            rows.append({})
    names = sorted({n for r in rows for n in r})
    data = {n: ("run", np.array([r.get(n, math.nan) for r in rows]), {}) for n in names}
    data["failed"] = ("run", np.array(failed), {"long_name": "NaN or Inf in the run's state"})
    data["body_rate_norm"] = (("run", "history_time"), np.array(rate_hist),
                              {"units": "rad/s", "long_name": "|w_bn|, decimated"})
    if nadir_hist:
        data["nadir_error_deg"] = (("run", "history_time"), np.array(nadir_hist),
                                   {"units": "deg", "long_name": "payload nadir error, decimated"})
    return xr.Dataset(data, coords={
        "seed": ("run", np.asarray(seeds)),
        "history_time": ("history_time", ds["time"].values[::stride], {"units": "s"})},
        attrs={"chunk_wall_s": time.perf_counter() - t0,
               "compile_time_s": float(ds.attrs["compile_time_s"])})


class CampaignError(ValueError):
    """A campaign that cannot start or resume; the message says why and what to do."""


def _local(tasks, workers: int = 1) -> Iterator:
    """In this process, or in ``workers`` spawned processes (one chunk each at a time)."""
    if workers <= 1:
        for task in tasks:
            yield task, simulate_chunk(*task[1:])
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(simulate_chunk, *task[1:]): task for task in tasks}
        for future in as_completed(futures):
            yield futures[future], future.result()


def _dask(address: str | None, tasks) -> Iterator:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise CampaignError("--executor dask needs the optional extra: pip install "
                            "'adcskit[dask]'") from None
    import os

    cluster = None
    if address is None:
        cluster = LocalCluster(n_workers=os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=None)
    client = Client(cluster if cluster is not None else address)
    try:
        futures = {client.submit(simulate_chunk, *task[1:], pure=False): task for task in tasks}
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def executor_map(executor: str, workers: int = 1) -> Callable:
    if executor == "local":
        return lambda tasks: _local(tasks, workers)
    if executor == "dask":
        return lambda tasks: _dask(None, tasks)
    if executor.startswith("dask://"):
        return lambda tasks: _dask(executor.removeprefix("dask://"), tasks)
    raise CampaignError(f"--executor {executor!r}: expected local, dask or dask://HOST:PORT")


def run_campaign(scenario, runs: int, out: Path, chunk: int = 64, executor: str = "local",
                 resume: bool = False, progress: Callable | None = None,
                 workers: int = 1) -> dict:
    """Run the campaign into ``out``; returns the summary (also written as summary.json).

    ``workers``: processes of the local executor. ``progress(done_runs, total_runs)`` is
    called after each chunk."""
    from adcskit.campaign.report import write_campaign_report
    from adcskit.scenario import load_scenario, to_toml

    if runs < 1 or chunk < 1 or workers < 1:
        raise CampaignError(f"--runs {runs}, --chunk {chunk}, --workers {workers}: expected "
                            "positive integers")
    base = load_scenario(scenario)
    scenario_toml = to_toml(base)
    seed0 = base.simulation.seed
    manifest = {"scenario_toml": scenario_toml, "runs": runs, "chunk": chunk, "seed0": seed0}
    chunks_dir = out / "chunks"
    manifest_path = out / "campaign.json"
    if manifest_path.exists():
        if not resume:
            raise CampaignError(f"{out} holds a campaign already; expected --resume to "
                                "continue it, or another --out")
        previous = json.loads(manifest_path.read_text())
        for key in ("scenario_toml", "chunk", "seed0"):
            if previous[key] != manifest[key]:
                raise CampaignError(f"--resume: {key} differs from the campaign in {out}; "
                                    "expected the same scenario and --chunk")
    elif resume:
        raise CampaignError(f"--resume: no campaign in {out} (no campaign.json)")
    chunks_dir.mkdir(parents=True, exist_ok=True)
    write_json(manifest, manifest_path)

    n_chunks = math.ceil(runs / chunk)
    path_of = [chunks_dir / f"chunk-{k:05d}.nc" for k in range(n_chunks)]
    todo = [(k, scenario_toml, list(range(seed0 + k * chunk, seed0 + min(runs, (k + 1) * chunk))))
            for k in range(n_chunks) if not path_of[k].exists()]
    done_runs = runs - sum(len(t[2]) for t in todo)
    if progress is not None:
        progress(done_runs, runs)
    t0 = time.perf_counter()
    for task, result in executor_map(executor, workers)(todo):
        write_netcdf(result, path_of[task[0]])
        done_runs += len(task[2])
        _assemble(path_of, out / "campaign.nc", scenario_toml, runs)
        if progress is not None:
            progress(done_runs, runs)
    wall = time.perf_counter() - t0
    if not todo:
        _assemble(path_of, out / "campaign.nc", scenario_toml, runs)
    with xr.open_dataset(out / "campaign.nc", engine="h5netcdf") as ds:
        ds = ds.load()
    summary = campaign_summary(ds)
    summary.update({"scenario": base.name, "executor": executor, "chunk": chunk,
                    "wall_time_s_this_session": wall,
                    "runs_computed_this_session": sum(len(t[2]) for t in todo)})
    write_json(summary, out / "summary.json")
    write_campaign_report(ds, summary, scenario_toml, out)
    return summary


def _assemble(paths: list[Path], target: Path, scenario_toml: str, runs: int) -> None:
    parts = []
    for p in paths:
        if p.exists():
            with xr.open_dataset(p, engine="h5netcdf") as d:
                parts.append(d.load())
    ds = xr.concat(parts, dim="run", data_vars="all", coords="minimal", compat="override",
                   join="outer", combine_attrs="override")  # variables keep their units
    ds.attrs = {"scenario_toml": scenario_toml, "runs_planned": runs,
                "runs_done": int(ds.sizes["run"])}
    write_netcdf(ds, target)


def campaign_summary(ds: xr.Dataset) -> dict:
    """p50, p95, p99 and max of every metric over the runs that did not fail."""
    ok = ~ds["failed"].values.astype(bool)
    metrics = {}
    for name, var in ds.data_vars.items():
        if var.dims != ("run",) or name == "failed":
            continue
        x = var.values[ok].astype(float)
        x = x[np.isfinite(x)]
        metrics[name] = ({"p50": float(np.percentile(x, 50)), "p95": float(np.percentile(x, 95)),
                          "p99": float(np.percentile(x, 99)), "max": float(x.max()),
                          "runs": int(x.size)} if x.size else {"runs": 0})
    return {"runs": int(ds.sizes["run"]), "failed": int((~ok).sum()),
            "failed_seeds": ds["seed"].values[~ok].tolist(), "metrics": metrics}
