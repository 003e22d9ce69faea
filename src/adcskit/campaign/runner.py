"""Monte Carlo campaigns: chunks of runs under ``jax.vmap``, locally or on a Dask cluster.

Run ``i`` of a campaign has the seed ``simulation.seed + i``: its dispersions and its noise
come from that seed alone, so it is the single run ``adcskit run SCENARIO --seed S``. A chunk
is the runs ``[k K, (k + 1) K)``; it is computed by ``simulate_chunk`` wherever the executor
puts it and written by this process to ``DIR/chunks/chunk-K.nc`` (temporary file, then
rename). As chunks finish ``DIR/campaign.nc`` is assembled anew from the finished chunks, again
atomically: after the last one, and before it at most every ``ASSEMBLE_EVERY_S`` (a growing
file rewritten after every chunk would cost the campaign time quadratic in its chunks). A
crash loses at most the chunks in flight, and ``--resume`` computes only the missing ones.

``DIR/campaign.json`` records the campaign (scenario, its SHA-256, runs, chunk, first seed) and
the SHA-256 of every finished chunk; it is first written with the first chunk, so that a start
refused before (a bad draw) leaves nothing that blocks the next one. A resume with other
parameters is refused; a chunk whose bytes, seeds, scenario or history length do not match the
record is computed again. A lock (``DIR/campaign.lock``) keeps a second campaign from writing
into the same folder, the draws of every run are validated before the first chunk is written,
and worker processes die with their parent. The folder may hold no run of ``adcskit run`` and
no symbolic link where the campaign writes; the temporary files a killed campaign left are
removed when the next one starts.
"""

import contextlib
import hashlib
import json
import math
import os
import re
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import xarray as xr

from adcskit.results.dataset import (
    CAMPAIGN_LOCK,
    RUN_MARKS,
    check_free_space,
    check_output_dir,
    refuse_outputs_of,
    remove_temporaries,
    unit_from_name,
    write_json,
    write_netcdf,
)

HISTORY_POINTS = 200
ASSEMBLE_EVERY_S = 10.0  # campaign.nc follows the finished chunks at most this often
BYTES_PER_RUN = 2 * (2 * HISTORY_POINTS + 100) * 8  # histories and metrics, chunk + campaign.nc
MANIFEST_FORMAT = 1
#: what a campaign writes into its folder, besides chunks/chunk-K.nc and campaign.lock
CAMPAIGN_FILES = ("campaign.json", "campaign.nc", "summary.json", "report.html", "metrics.png",
                  "envelopes.png")


#: summary entries that are the scenario's inputs, the same in every run: no percentiles
CONSTANTS = ("pointing_requirement_deg", "bound")  # the conservation check's bound


def flat_metrics(summary: dict) -> dict[str, float]:
    """The numeric metrics of one run's summary as flat names: lists of numbers get _x/_y/_z
    or _k; lists of events (slews) their count and the first event's numbers
    (``pointing_slews_count``, ``pointing_slews_first_duration_s``), mode switches the first
    one's time (``mode_switch_first_s``); a mode's name has its other characters as '_'
    (``modes_sun_safe_time_in_mode_s``); the scenario's constants are left out."""
    skip = {"scenario", "seed", "wall_time_s", "compile_time_s", "integration_steps",
            "detumble_threshold_rad_s", "settled_window_s", "target_frame", "total_time_s",
            "diverged", "knowledge"}  # knowledge: the campaign's own, over the runs
    out: dict[str, float] = {}

    def put(name, value):
        if isinstance(value, dict):
            for k, v in value.items():
                if k not in CONSTANTS:
                    put(f"{name}_{netcdf_name(k)}", v)
        elif isinstance(value, list) and name == "mode_switch_times_s":
            out["mode_switch_first_s"] = float(value[0]["time_s"]) if value else math.nan
        elif isinstance(value, list) and (not value or isinstance(value[0], dict)):
            out[f"{name}_count"] = float(len(value))
            for k, v in (value[0] if value else {}).items():
                if isinstance(v, int | float) and not isinstance(v, bool):
                    out[f"{name}_first_{k}"] = float(v)
        elif isinstance(value, list):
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
    return out


def drawn_parameters(base, drawn: list) -> dict:
    """Every dispersed field's drawn value per run (``drawn``: the runs' scenarios, as
    ``realise`` made them): ``drawn_<path>`` (run[, component]) with the field path and its
    unit; ``epoch_offset_s`` as seconds from the base epoch."""
    from adcskit.ephemeris.time import parse_epoch
    from adcskit.scenario import get_key

    runs = [sc.model_dump(mode="json") for sc in drawn]
    n_runs = len(runs)
    out = {}
    for path in base.dispersions:
        if path == "epoch_offset_s":
            t0 = parse_epoch(base.epoch_utc)
            values = [(parse_epoch(r["epoch_utc"]) - t0).total_seconds() for r in runs]
        elif path == "orbit.raan_deg" and base.orbit.model == "sgp4":
            values = [float(r["orbit"]["tle_line2"][17:25]) for r in runs]
        else:
            values = [get_key(r, path) for r in runs]
        array = np.asarray(values, float).reshape(n_runs, -1)
        name = "drawn_" + path.replace(".", "_")
        attrs = {"field": path, "units": unit_from_name(path.rsplit(".", 1)[-1]),
                 "long_name": f"drawn {path}"}
        if array.shape[1] == 1:
            out[name] = ("run", array[:, 0], attrs)
        else:
            out[name] = (("run", f"{name}_component"), array, attrs)
    return out


def simulate_chunk(scenario_toml: str, seeds: list[int], controller: str | None = None
                   ) -> xr.Dataset:
    """Per-run metrics and decimated histories of ``seeds`` (one vmap batch); ``controller``
    is a ``package.module:factory`` spec (imported where the chunk runs)."""
    import tomllib
    import warnings

    from adcskit.controller import load_controller
    from adcskit.ephemeris.time import EarthOrientationExtrapolated
    from adcskit.results.metrics import (
        BORESIGHTS,
        knowledge_error_deg,
        nadir_error_deg,
        summary,
        target_frame,
    )
    from adcskit.results.requirements import requirement_values
    from adcskit.scenario import realise, scenario_from_dict
    from adcskit.simulate import run_drawn

    base = scenario_from_dict(tomllib.loads(scenario_toml))
    t0 = time.perf_counter()
    drawn = [realise(base, s) for s in seeds]
    with warnings.catch_warnings():  # run_campaign says it once, not each worker
        warnings.simplefilter("ignore", EarthOrientationExtrapolated)
        ds = run_drawn(base, drawn, None if controller is None else load_controller(controller))
    n_time = ds.sizes["time"]
    stride = max(1, math.ceil(n_time / HISTORY_POINTS))
    frame = target_frame(base)
    rows, failed = [], []
    hist: dict[str, list] = {"body_rate_norm": [], "nadir_error_deg": [],
                             "pointing_error_deg": [], "knowledge_error_deg": []}
    req_values: dict[str, list] = {r.id: [] for r in base.requirements}
    for k, seed in enumerate(seeds):
        one = ds.isel(run=k)
        finite = all(bool(np.isfinite(one[v].values).all()) for v in ("w_bn_body", "q_bn"))
        failed.append(not finite)
        hist["body_rate_norm"].append(np.linalg.norm(one["w_bn_body"].values, axis=1)[::stride])
        if frame != "none":
            nadir = nadir_error_deg(one, base.metrics.boresight_body or BORESIGHTS[frame])
            hist["nadir_error_deg"].append(nadir[::stride])
        if "pointing_error_deg" in one:
            hist["pointing_error_deg"].append(one["pointing_error_deg"].values[::stride])
        knowledge = knowledge_error_deg(one)
        if knowledge is not None:
            hist["knowledge_error_deg"].append(knowledge[::stride])
        # the metrics read only the scenario's [metrics], controller, requirements and seed
        run_k = base.model_copy(update={"simulation": base.simulation.model_copy(
            update={"seed": seed})})
        rows.append(flat_metrics(summary(one, run_k)) if finite else {})
        for req in base.requirements:
            req_values[req.id].append(requirement_values(one, run_k, req) if finite else None)
    names = sorted({n for r in rows for n in r})
    data = {n: ("run", np.array([r.get(n, math.nan) for r in rows]),
                {"units": unit_from_name(n), "long_name": n.replace("_", " ")}) for n in names}
    data.update(drawn_parameters(base, drawn))
    data["failed"] = ("run", np.array(failed), {"long_name": "NaN or Inf in the run's state"})
    for name, (units, long_name) in HISTORIES.items():
        if hist[name]:
            data[name] = (("run", "history_time"), np.array(hist[name]),
                          {"units": units, "long_name": f"{long_name}, decimated"})
    for req in base.requirements:
        data.update(requirement_variable(req, req_values[req.id], n_time))
    series = {"time": ("time", ds["time"].values, {"units": "s", "long_name": "time since "
                                                   "epoch"})} if n_time_series(data) else {}
    if "P_est" in ds:  # an estimator: what its consistency per mode is made of
        data.update(knowledge_variables(ds, stride))
    return xr.Dataset(data, coords={
        **series, "seed": ("run", np.asarray(seeds)),
        "history_time": ("history_time", ds["time"].values[::stride], {"units": "s"})},
        attrs={"chunk_wall_s": time.perf_counter() - t0,
               "compile_time_s": float(ds.attrs["compile_time_s"]),
               "scenario_sha256": sha256_text(scenario_toml)})


#: the decimated histories a chunk keeps per run: name -> (units, description)
HISTORIES = {"body_rate_norm": ("rad/s", "|w_bn|"),
             "nadir_error_deg": ("deg", "payload nadir error"),
             "pointing_error_deg": ("deg", "boresight error of the pointing law"),
             "knowledge_error_deg": ("deg", "|dtheta| of the estimate")}


def n_time_series(data: dict) -> int:
    """How many of a chunk's variables are (run, time) requirement series."""
    return sum(1 for dims, *_ in data.values() if dims == ("run", "time"))


def bytes_per_run(base) -> int:
    """What a run costs campaign.nc and its chunk: ``BYTES_PER_RUN``, and the float32 index
    values of each requirement that is a time series."""
    from adcskit.scenario.requirements import PER_RUN

    series = sum(1 for r in base.requirements if r.index not in PER_RUN)
    samples = int(base.duration_s / base.simulation.log_interval_s) + 2
    return BYTES_PER_RUN + 2 * 4 * samples * series


def netcdf_name(text: str) -> str:
    """``text`` with each character other than a letter, a digit or '_' as '_'."""
    return re.sub(r"[^0-9A-Za-z_]", "_", text)


def requirement_name(req) -> str:
    """campaign.nc's variable of a requirement's index values: ``requirement_<id>``."""
    return "requirement_" + netcdf_name(req.id)


def requirement_variable(req, values: list, n_time: int) -> dict:
    """``requirement_<id>``: each run's index values of ``req`` (run, time) as float32 (NaN
    where it does not apply), or its one number per run (run,); a failed run's are NaN."""
    from adcskit.scenario.requirements import PER_RUN

    name = requirement_name(req)
    attrs = {"requirement": req.id, "index": req.index,
             "units": "s" if req.index == "detumble-time" else
             {"pointing": "rad", "knowledge": "rad", "rate": "rad/s"}.get(
                 req.kind, "N m s" if req.index.endswith("momentum") else "rad/s"),
             "long_name": f"{req.index} of requirement {req.id}"}
    if req.index in PER_RUN:
        x = np.array([np.nan if v is None else v for v in values], float)
        return {name: ("run", x, attrs)}
    x = np.array([np.full(n_time, np.nan) if v is None else v for v in values], np.float32)
    return {name: (("run", "time"), x, attrs)}


def sha256_text(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def sha256_file(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


class CampaignError(ValueError):
    """A campaign that cannot start or resume; the message says why and what to do."""


def available_cores() -> int:
    """The cores this process may run on (its affinity set where the system has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


@contextlib.contextmanager
def _local(workers: int = 1):
    """Chunks in this process, or in ``workers`` processes (one chunk each at a time) that
    start at once: forked where ``_start_method`` finds it safe (they begin with this
    process's imports), spawned otherwise (they import the loop while the caller checks the
    draws). ``run(tasks)`` hands all the chunks to the workers at once and returns their
    results in completion order; on an error the workers end at once, running chunks too."""
    if workers <= 1:
        yield lambda tasks: ((task, simulate_chunk(*task[1:])) for task in tasks)
        return
    import multiprocessing
    import sys
    from concurrent.futures import ProcessPoolExecutor, as_completed

    method = _start_method()
    if method == "fork":
        xr.Dataset({"x": ("x", np.zeros(1))})  # xarray's first Dataset imports dask.array if
        # installed (0.4 s): here once, not in every worker
        sys.stdout.flush()  # a child would write out what is still buffered a second time
        sys.stderr.flush()
    with tempfile.TemporaryDirectory(prefix="adcskit-compile-") as compile_dir:
        pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context(method),
                                   initializer=_start_worker, initargs=(os.getpid(), compile_dir))
        for _ in range(workers):  # a process per task submitted to a busy pool: all start now
            pool.submit(int)

        def run(tasks):
            futures = {pool.submit(simulate_chunk, *task[1:]): task for task in tasks}
            return ((futures[f], f.result()) for f in as_completed(futures))

        try:
            yield run
        except BaseException:
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()  # a refused or interrupted campaign waits for no chunk
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        # every chunk is in: the idle workers exit while this process writes the report
        pool.shutdown(wait=False)


def _start_method() -> str:
    """How the local workers start: "fork" on Linux when it is safe, so that they begin with
    this process's imports instead of 2.3 s of CPU each; "spawn" otherwise. Safe means no
    other thread of this process runs Python and XLA has not started here (its client is
    multithreaded; a fork copies only the forking thread)."""
    import sys
    import threading

    if not sys.platform.startswith("linux") or threading.active_count() > 1:
        return "spawn"
    if "jax" not in sys.modules:  # not even imported (the command line's case): the workers
        return "fork"  # import it themselves, side by side
    try:
        from jax._src.xla_bridge import backends_are_initialized
    except ImportError:  # another JAX: do not guess
        return "spawn"
    return "spawn" if backends_are_initialized() else "fork"


def _start_worker(parent_pid: int, compile_dir: str) -> None:
    """A worker's start: it dies with its parent, closes the campaign locks a fork copied,
    imports the loop (a forked worker has it), compiles each program once for the whole
    campaign (``adcskit.simulate.PROGRAMS.share``), and later ends without the
    interpreter's teardown (XLA's and the modules', ~0.4 s of CPU, taken from the parent's
    report): it holds no file, and its results have gone through the pipe."""
    import atexit

    die_with_parent(parent_pid)
    for fd in _HELD_LOCKS:
        os.close(fd)
    _HELD_LOCKS.clear()
    import adcskit.results.metrics  # noqa: F401
    import adcskit.simulate

    adcskit.simulate.PROGRAMS.share(compile_dir)
    atexit.register(_exit_at_once)  # last registered, first run


def _exit_at_once() -> None:
    import sys

    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def die_with_parent(parent_pid: int) -> None:
    """Make this worker process end when its parent does, even on SIGKILL: the kernel's
    parent-death signal on Linux, and everywhere a thread that watches the parent."""
    import signal
    import sys
    import threading

    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG

    def watch():
        while os.getppid() == parent_pid:
            time.sleep(1.0)
        os._exit(1)

    if os.getppid() != parent_pid:
        os._exit(1)
    threading.Thread(target=watch, daemon=True).start()


def _dask(address: str | None, tasks) -> Iterator:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise CampaignError("--executor dask needs the optional extra: pip install "
                            "'adcskit[dask]'") from None
    cluster = None
    if address is None:  # one worker a core, at most one a chunk
        cluster = LocalCluster(n_workers=max(1, min(len(tasks), available_cores())),
                               threads_per_worker=1, processes=True, dashboard_address=None)
    try:
        client = Client(cluster if cluster is not None else address, timeout="10s")
    except (OSError, TimeoutError) as exc:
        raise CampaignError(f"--executor dask://{address}: cannot reach the scheduler "
                            f"({type(exc).__name__}); expected a running dask scheduler at "
                            "HOST:PORT") from None
    try:
        futures = {client.submit(simulate_chunk, *task[1:], pure=False): task for task in tasks}
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


@contextlib.contextmanager
def executor_map(executor: str, workers: int = 1):
    """A context giving ``run(tasks)``, an iterator of (task, chunk result) in completion
    order; local workers start when the context opens."""
    if executor == "local":
        with _local(workers) as run:
            yield run
    elif executor == "dask":
        yield lambda tasks: _dask(None, tasks)
    elif executor.startswith("dask://"):
        yield lambda tasks: _dask(executor.removeprefix("dask://"), tasks)
    else:
        raise CampaignError(f"--executor {executor!r}: expected local, dask or dask://HOST:PORT")


def run_campaign(scenario, runs: int, out: Path, chunk: int = 64, executor: str = "local",
                 resume: bool = False, progress: Callable | None = None,
                 workers: int = 1, controller: str | None = None) -> dict:
    """Run the campaign into ``out``; returns the summary (also written as summary.json).

    ``workers``: processes of the local executor, at most one a chunk to run and one a core
    (``available_cores``). ``progress(done_runs, total_runs)`` is
    called after each chunk. ``controller``: ``package.module:factory`` of a user's
    controller (``adcskit.Controller``) replacing the scenario's ``[fsw]``."""
    from adcskit.scenario import load_scenario, to_toml
    from adcskit.scenario.budget import memory_limit_bytes
    from adcskit.scenario.schema import MAX_SEED

    base = load_scenario(scenario)
    if runs < 1 or chunk < 1 or workers < 1:
        raise CampaignError(f"--runs {runs}, --chunk {chunk}, --workers {workers}: expected "
                            "positive integers")
    _warn_if_extrapolated(base)
    seed0 = base.simulation.seed
    if controller is not None:
        from adcskit.controller import load_controller

        try:
            load_controller(controller)  # fail here, not in every worker
        except ValueError as exc:
            raise CampaignError(str(exc)) from None
    if seed0 + runs - 1 > MAX_SEED:
        raise CampaignError(f"--runs {runs}: seeds from {seed0} would pass {MAX_SEED}; "
                            "expected fewer runs or a smaller simulation.seed")
    in_memory = runs * bytes_per_run(base)  # campaign.nc is assembled in memory, beside the chunks
    if in_memory > memory_limit_bytes():
        raise CampaignError(f"--runs {runs}: campaign.nc would need about "
                            f"{in_memory / 2**30:.3g} GiB of memory; expected at most "
                            f"{memory_limit_bytes() / 2**30:.3g} GiB (half this machine's)")
    out = check_output_dir(out)
    refuse_outputs_of(out, RUN_MARKS, "a run of adcskit run")
    check_free_space(out, runs * bytes_per_run(base))
    scenario_toml = to_toml(base)
    with _locked(out):
        _own_folder(out)
        manifest = _manifest(out, {"format": MANIFEST_FORMAT, "scenario_toml": scenario_toml,
                                   "scenario_sha256": sha256_text(scenario_toml), "runs": runs,
                                   "chunk": chunk, "seed0": seed0, "controller": controller},
                             resume)
        n_chunks = math.ceil(runs / chunk)
        tasks = [(k, scenario_toml, list(range(seed0 + k * chunk,
                                               seed0 + min(runs, (k + 1) * chunk))), controller)
                 for k in range(n_chunks)]
        todo = [t for t in tasks if not _chunk_is_sound(out, manifest, t)]
        with executor_map(executor, max(1, min(workers, len(todo), available_cores()))) \
                as run_tasks:
            results = run_tasks(todo)  # the local workers start on the first chunks
            # meanwhile: the check that every draw is valid, finished before the first chunk
            # is written, and the report's import (matplotlib, ~0.5 s)
            check = _DrawCheck(base, range(seed0, seed0 + runs) if base.dispersions else ())
            from adcskit.campaign.report import write_campaign_report

            summary, campaign = _compute(out, manifest, tasks, todo,
                                         check.before_first(results), progress)
    summary.update({"scenario": base.name, "executor": executor, "chunk": chunk})
    write_json(summary, out / "summary.json")
    write_campaign_report(campaign, summary, scenario_toml, out)
    return summary


class _DrawCheck:
    """``realise(base, seed)`` of every seed, begun in a thread at the lowest CPU priority
    (Linux: the thread's nice value 19) so that it runs in the time the cores would idle,
    while the workers wait for the compilation they share, instead of beside them; ``finish``
    checks the seeds that thread has not reached yet, at its caller's priority."""

    def __init__(self, base, seeds):
        import threading

        self._base, self._seeds, self._lock = base, iter(seeds), threading.Lock()
        self._errors: list = []  # (seed, exception)
        self._thread = threading.Thread(target=self._lowest_priority, daemon=True)
        self._thread.start()

    def _lowest_priority(self):
        import sys
        import threading

        if sys.platform.startswith("linux"):  # there a thread's own id: this thread alone
            with contextlib.suppress(OSError):
                os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 19)
        self._check()

    def _check(self):
        from adcskit.scenario import realise

        while not self._errors:
            with self._lock:
                seed = next(self._seeds, None)
            if seed is None:
                return
            try:
                realise(self._base, seed)
            except Exception as exc:  # raised by finish()
                self._errors.append((seed, exc))

    def finish(self) -> None:
        """Check the seeds left here, and raise the error of the first invalid draw."""
        self._check()
        self._thread.join()
        if self._errors:
            raise min(self._errors, key=lambda e: e[0])[1]

    def before_first(self, results: Iterator) -> Iterator:
        """``results``, the check finished before the first is given (a chunk whose
        computation failed on a draw the check refuses gives the check's error)."""
        end = object()
        try:
            first = next(results, end)
        except Exception:
            self.finish()
            raise
        self.finish()
        if first is not end:
            yield first
            yield from results


def _compute(out: Path, manifest: dict, tasks: list, todo: list, results: Iterator,
             progress: Callable | None) -> tuple[dict, xr.Dataset]:
    """Write the chunks still to do as ``results`` gives them ((task, chunk) pairs);
    (summary, campaign.nc as read back)."""
    runs = manifest["runs"]
    done_runs = runs - sum(len(t[2]) for t in todo)
    if progress is not None:
        progress(done_runs, runs)
    t0 = assembled = time.perf_counter()
    read: dict = {}
    for k, (task, result) in enumerate(results, 1):
        path = _chunk_path(out, task[0])
        path.parent.mkdir(exist_ok=True)  # a new campaign's first chunk: its record follows
        write_netcdf(result, path)
        manifest.setdefault("history_points", result.sizes["history_time"])
        manifest["chunks"][path.name] = {"seeds": task[2][:1] + task[2][-1:],
                                         "sha256": sha256_file(path)}
        write_json(manifest, out / "campaign.json")
        done_runs += len(task[2])
        if k == len(todo) or time.perf_counter() - assembled >= ASSEMBLE_EVERY_S:
            _assemble(out, manifest, tasks, read)
            assembled = time.perf_counter()
        if progress is not None:
            progress(done_runs, runs)
    if not todo:
        _assemble(out, manifest, tasks)
    with xr.open_dataset(out / "campaign.nc", engine="h5netcdf") as ds:
        campaign = ds.load()
    summary = campaign_summary(campaign)
    summary.update({"wall_time_s_this_session": time.perf_counter() - t0,
                    "runs_computed_this_session": sum(len(t[2]) for t in todo)})
    return summary, campaign


def _warn_if_extrapolated(base) -> None:
    """The Earth-orientation warning of ``adcskit.ephemeris.time``, once for the campaign."""
    import warnings

    from adcskit.ephemeris.time import (
        EarthOrientationExtrapolated,
        extrapolation_note,
        orientation_extrapolated,
    )

    offset = base.dispersions.get("epoch_offset_s")
    spread = 0.0 if offset is None else 10 * 86400.0  # drawn epochs: look a little further
    if orientation_extrapolated(base.epoch_utc, base.duration_s + spread):
        warnings.warn(EarthOrientationExtrapolated(extrapolation_note()), stacklevel=3)


def _chunk_path(out: Path, k: int) -> Path:
    return out / "chunks" / f"chunk-{k:05d}.nc"


def _own_folder(out: Path) -> None:
    """Refuse a symbolic link where the campaign writes (a planted ``chunks`` link would take
    the chunks out of ``out``), and remove the temporary files a killed campaign left."""
    for name in (*CAMPAIGN_FILES, "chunks"):
        if (out / name).is_symlink():
            raise CampaignError(f"{out / name}: a symbolic link; expected the campaign's own "
                                f"{'folder' if name == 'chunks' else 'file'} (remove the link)")
    chunks = out / "chunks"
    if chunks.exists() and not chunks.is_dir():
        raise CampaignError(f"{chunks}: not a folder; expected the campaign's chunks folder")
    remove_temporaries(out, CAMPAIGN_FILES)
    remove_temporaries(chunks, ["chunk-*.nc"])


@contextlib.contextmanager
def _locked(out: Path):
    """Hold ``out/campaign.lock`` exclusively (refused at once if another campaign holds it)."""
    import fcntl

    path = out / CAMPAIGN_LOCK
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    except OSError as exc:
        why = "a symbolic link" if path.is_symlink() else exc.strerror
        raise CampaignError(f"{path}: cannot take the campaign's lock ({why}); expected a "
                            "regular file or none") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise CampaignError(f"{out}: another campaign is writing into it (campaign.lock "
                                "is held); expected one campaign per folder") from None
        _HELD_LOCKS.add(fd)
        yield
    finally:
        _HELD_LOCKS.discard(fd)
        os.close(fd)


#: descriptors of the campaign locks this process holds: a forked worker closes its copies,
#: which would otherwise hold the lock on after the campaign (flock follows the descriptor)
_HELD_LOCKS: set[int] = set()


def _manifest(out: Path, wanted: dict, resume: bool) -> dict:
    """The campaign record of ``out``: new (written with the first chunk, so that a start
    refused before it leaves none), or the one being resumed if it matches."""
    path = out / "campaign.json"
    if not path.exists():
        if resume:
            raise CampaignError(f"--resume: no campaign in {out} (no campaign.json)")
        return {**wanted, "chunks": {}}
    if not resume:
        raise CampaignError(f"{out} holds a campaign already; expected --resume to "
                            "continue it, or another --out")
    from adcskit.scenario.loading import open_regular

    try:
        with open_regular(path) as f:  # a FIFO would wait for a writer
            previous = json.load(f)
        if not isinstance(previous.get("chunks"), dict):
            raise ValueError("no chunks table")
    except (OSError, ValueError, UnicodeDecodeError, AttributeError) as exc:
        cause = exc.strerror if isinstance(exc, OSError) else exc
        raise CampaignError(f"--resume: {path} is not a campaign record ({cause}); expected "
                            "the campaign.json adcskit wrote, or another --out") from None
    for key in ("format", "scenario_sha256", "runs", "chunk", "seed0", "controller"):
        if previous.get(key) != wanted[key]:
            shown = "the scenario" if key == "scenario_sha256" else \
                f"{key} ({wanted[key]}, was {previous.get(key)!r})"
            raise CampaignError(f"--resume: {key} differs from the campaign in {out}: "
                                f"{shown}; expected the same scenario, --runs and --chunk")
    return previous


def _chunk_is_sound(out: Path, manifest: dict, task) -> bool:
    """Whether chunk ``task`` is on disk with the bytes recorded for it, its seeds, the
    campaign's scenario and the history length of the campaign's first chunk; a chunk that is
    not is removed (and computed again)."""
    k, scenario_toml, seeds = task[:3]
    path = _chunk_path(out, k)
    record = manifest["chunks"].get(path.name)
    sound = False
    if record is not None and path.is_file() and not path.is_symlink():
        try:
            if sha256_file(path) == record.get("sha256"):
                with xr.open_dataset(path, engine="h5netcdf") as d:
                    sound = (d["seed"].values.tolist() == seeds
                             and d.attrs.get("scenario_sha256") == sha256_text(scenario_toml)
                             and d.sizes["history_time"] == manifest.get("history_points"))
        except (OSError, ValueError, KeyError):
            sound = False
    if not sound:
        manifest["chunks"].pop(path.name, None)
        path.unlink(missing_ok=True)
    return sound


def _assemble(out: Path, manifest: dict, tasks: list, read: dict | None = None) -> None:
    """campaign.nc from the finished chunks' files; ``read`` keeps each chunk as read (by its
    name and SHA-256), so that assembling after every chunk reads each file once."""
    read = {} if read is None else read
    parts = []
    for k, *_ in tasks:
        path = _chunk_path(out, k)
        if path.name in manifest["chunks"]:
            key = (path.name, manifest["chunks"][path.name]["sha256"])
            if key not in read:
                with xr.open_dataset(path, engine="h5netcdf") as d:
                    read[key] = d.load()
            parts.append(read[key])
    ds = xr.concat(parts, dim="run", data_vars="all", coords="minimal", compat="override",
                   join="outer", combine_attrs="override")  # variables keep their units
    from adcskit import __version__

    ds.attrs = {"Conventions": "CF-1.10", "source": f"adcskit {__version__}",
                "title": "adcskit campaign: per-run metrics, drawn parameters, histories",
                "scenario_toml": manifest["scenario_toml"], "runs_planned": manifest["runs"],
                "runs_done": int(ds.sizes["run"])}
    write_netcdf(ds, out / "campaign.nc")


def knowledge_variables(ds: xr.Dataset, stride: int) -> dict:
    """``results.knowledge.knowledge_history`` of a batch as campaign variables
    ``knowledge_<name>`` on (run, history_time); the mode names in the attrs of
    ``knowledge_mode``."""
    from adcskit.results.knowledge import knowledge_history, mode_names

    names = ", ".join(f"{k} {v}" for k, v in mode_names(ds).items())
    out = {}
    for name, value in knowledge_history(ds, stride).items():
        dims = ("run", "history_time") + (("axis",) if value.ndim == 3 else ())
        attrs = {"long_name": f"active mode: {names}"} if name == "mode" else {
            "long_name": f"MEKF consistency: {name}, every {stride} logged samples"}
        out[f"knowledge_{name}"] = (dims, value, attrs)
    return out


P99_MIN_RUNS = 100  # below this the 99th percentile is an interpolation of the largest runs


def campaign_summary(ds: xr.Dataset) -> dict:
    """p50, p95, p99 and max of every metric over the runs that did not fail, with its unit
    and how many runs reached it ("0 of N runs": none); p99 of fewer than 100 runs is
    flagged (``p99_reliable``); with an estimator, its consistency per mode over the runs
    (``results.knowledge.consistency_from_history``: run-averaged NEES against its 95 % band,
    per-axis fraction within 3 sigma, innovation whiteness)."""
    ok = ~ds["failed"].values.astype(bool)
    metrics = {}
    for name, var in ds.data_vars.items():
        if var.dims != ("run",) or name == "failed" or name.startswith(("drawn_",
                                                                           "requirement_")):
            continue
        x = var.values[ok].astype(float)
        x = x[np.isfinite(x)]
        stats = {"units": var.attrs.get("units", unit_from_name(name)), "runs": int(x.size),
                 "reached": f"{x.size} of {int(ok.sum())} runs"}
        if x.size:
            stats.update({"p50": float(np.percentile(x, 50)), "p95": float(np.percentile(x, 95)),
                          "p99": float(np.percentile(x, 99)), "max": float(x.max()),
                          "p99_reliable": bool(x.size >= P99_MIN_RUNS)})
        metrics[name] = stats
    out = {"runs": int(ds.sizes["run"]), "failed": int((~ok).sum()),
           "failed_seeds": ds["seed"].values[~ok].tolist(), "metrics": metrics}
    if "knowledge_nees" in ds:
        from adcskit.results.knowledge import consistency_from_history, mode_names

        hist = {name.removeprefix("knowledge_"): ds[name].values[ok] for name in ds.data_vars
                if name.startswith("knowledge_")}
        out["knowledge"] = consistency_from_history(
            hist, mode_names(xr.Dataset({"mode": ds["knowledge_mode"]})))
    return out
