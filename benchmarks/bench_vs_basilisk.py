"""adcskit against Basilisk on the same B-dot detumble, timed in one invocation.

The case of ``../shared/benchmarks/basilisk/bench_bdot.py``: Compass-1 inertia, the orbit of
Table 7.1 as Keplerian elements, epoch 2025-01-01, point-mass gravity and gravity gradient,
the field (IGRF-14 here, WMM2025 there, or both a centred dipole), an ideal magnetometer and
B-dot at 2 Hz (m = -4000 dB/dt, per-axis clip at 0.052 A m^2), RK4 at 0.1 s, one orbit.
Differences that remain: Basilisk differentiates B by a backward difference, adcskit by the
state-variable filter of Gießelmann eq. 5.13; Basilisk integrates the orbit with RK4, adcskit
takes it from the Kepler solution.

    .venv/bin/python benchmarks/bench_vs_basilisk.py --bsk-python /path/to/bsk-venv/bin/python
    (make bench creates benchmarks/.bsk-venv with bsk==2.12.1)

Prints one table and writes benchmarks/results/vs_basilisk.json. Figures: Basilisk's
ExecuteSimulation time only (its imports and set-up excluded, which favours it), best of
--reps; adcskit's compiled execution (compile time reported apart), single run best of --reps,
and a --campaign-runs campaign through ``run_campaign`` in a fresh process that has imported
``adcskit.campaign``, with one worker process per core (their start-up and compilation,
metrics, files and report included). The three are measured
back to back in each of --rounds rounds, so that each ratio divides figures taken seconds
apart (the machine's speed drifts over minutes); the summary is the median over the rounds.
Each round also runs the campaign's runs through the minimal loop of the case
(``minimal_model``, C, one thread per core) and checks that it gives the same settling times.
A vmap batch of --batch runs is timed once per field against the median Basilisk figure.
"""

import argparse
import functools
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
BSK_DIR = HERE.parent.parent / "shared" / "benchmarks" / "basilisk"


def scenario_dict(field: str, dispersed: bool = False) -> dict:
    d = {
        "name": f"bench-bdot-{field}", "epoch_utc": "2025-01-01T00:00:00Z",
        "spacecraft": {"inertia_kg_m2": [1.98e-3, 2.10e-3, 1.88e-3]},
        "orbit": {"model": "kepler", "semi_major_axis_km": 7070.8, "eccentricity": 0.0018343,
                  "inclination_deg": 98.182, "raan_deg": 139.4794, "arg_perigee_deg": 119.496,
                  "true_anomaly_deg": 240.808},
        "environment": {"magnetic_field": "igrf" if field == "wmm" else "dipole",
                        "gravity_gradient": True},
        "initial": {"w_bn_body_rad_s": [0.25, -0.15, 0.15]},
        "simulation": {"step_s": 0.1, "duration_s": 5920.0, "log_interval_s": 10.0},
        "fsw": {"controller": "bdot", "period_s": 0.5,
                "bdot": {"gain": -4000.0, "cutoff_rad_s": 2.0}},
        "actuators": {"magnetorquer": {"max_dipole_am2": 0.052, "saturation": "per-axis-clip"}},
    }
    if dispersed:
        d["dispersions"] = {"initial.w_bn_body_rad_s": {
            "distribution": "uniform", "low": -0.3, "high": 0.3, "apply": "set"}}
    return d


def basilisk(python: str, field: str, reps: int) -> dict:
    runs = []
    for _ in range(reps):
        out = subprocess.run([python, str(BSK_DIR / "bench_bdot.py"), "--field", field],
                             capture_output=True, text=True, check=True)
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    best = min(runs, key=lambda r: r["exec_s"])
    return {"exec_s": best["exec_s"], "exec_s_all": [r["exec_s"] for r in runs],
            "t_below_s": best["t_stays_below"] or best["t_first_below"]}


def adcskit_single(field: str, reps: int) -> dict:
    from adcskit.results.metrics import settling_time
    from adcskit.scenario import scenario_from_dict
    from adcskit.simulate import execute, prepare

    t0 = time.perf_counter()
    prep = prepare(scenario_from_dict(scenario_dict(field)))
    ephemeris_s = time.perf_counter() - t0
    state = prep.initial_state(0)
    times, compile_s = [], None
    for _ in range(reps + 1):
        _, logs, c, wall = execute(prep, state)
        compile_s = c if compile_s is None else compile_s
        times.append(wall)
    w = np.linalg.norm(logs["w_bn_body"], axis=1)
    t = np.arange(w.size) * prep.scenario.simulation.log_interval_s
    return {"exec_s": min(times[1:]), "compile_s": compile_s, "ephemeris_s": ephemeris_s,
            "t_below_s": settling_time(t, w, 0.005)}


def adcskit_batch(field: str, runs: int) -> dict:
    from adcskit.scenario import scenario_from_dict
    from adcskit.simulate import run_batch

    sc = scenario_from_dict(scenario_dict(field, dispersed=True))
    run_batch(sc, range(runs))  # compile
    t0 = time.perf_counter()
    ds = run_batch(sc, range(runs))
    return {"runs": runs, "total_s": time.perf_counter() - t0,
            "exec_s": float(ds.attrs["wall_time_s"])}


def adcskit_campaign(field: str, runs: int, chunk: int, keep: tuple = ()) -> dict:
    from adcskit.scenario import scenario_from_dict

    return timed_campaign(scenario_from_dict(scenario_dict(field, dispersed=True)), runs, chunk,
                          keep)


#: the timed campaign's process: a fresh Python that has imported ``adcskit.campaign``, as the
#: ``adcskit campaign`` command has when it starts the campaign (XLA not started, so that its
#: workers are forked); prints the wall time of ``run_campaign``
_CAMPAIGN = """
import sys, time
from pathlib import Path
from adcskit.campaign import run_campaign
from adcskit.scenario import load_scenario
toml, runs, chunk, out, workers = sys.argv[1:]
t0 = time.perf_counter()
run_campaign(load_scenario(toml), int(runs), Path(out), chunk=int(chunk), workers=int(workers))
print(time.perf_counter() - t0)
"""


def timed_campaign(sc, runs: int, chunk: int, keep: tuple = ()) -> dict:
    """``sc``'s campaign as ``adcskit campaign`` runs it, everything included: one worker
    process per core, each compiling its own loop; its metrics, files and report (the
    interpreter's start and ``import adcskit.campaign`` excluded). ``keep``: per-run
    variables of campaign.nc returned (read after the timing)."""
    import os

    import xarray as xr

    from adcskit.scenario import to_toml

    workers = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as tmp:
        toml, out = Path(tmp) / "s.toml", Path(tmp) / "c"
        toml.write_text(to_toml(sc))
        done = subprocess.run([sys.executable, "-c", _CAMPAIGN, str(toml), str(runs),
                               str(chunk), str(out), str(workers)],
                              capture_output=True, text=True, check=True)
        result = {"runs": runs, "chunk": chunk, "workers": workers,
                  "total_s": float(done.stdout.split()[-1])}
        with xr.open_dataset(out / "campaign.nc", engine="h5netcdf") as ds:
            result.update({name: ds[name].values for name in keep})
        return result


def minimal_model(field: str, runs: int, campaign: dict | None = None) -> dict:
    """The minimal loop of this case (``minimal_bdot.c``, compiled here with -O3, one thread
    per core) on the campaign's runs: its wall time, everything in it included, and, given
    ``campaign`` (``timed_campaign`` keeping ``detumble_time_s`` and
    ``final_body_rate_rad_s``), how many settling times equal the campaign's and how far the
    final rates are. Empty when there is no C compiler."""
    import os
    import shutil

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        return {}
    world, w0 = _minimal_inputs(field, runs)
    threads = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        subprocess.run([cc, "-O3", "-march=native", "-pthread", str(HERE / "minimal_bdot.c"),
                        "-o", str(tmp / "minimal"), "-lm"], check=True)
        world.tofile(tmp / "world.bin")
        w0.tofile(tmp / "initial.bin")
        t0 = time.perf_counter()
        subprocess.run([str(tmp / "minimal"), str(tmp / "world.bin"), str(tmp / "initial.bin"),
                        str(tmp / "out.bin"), str(threads)], check=True, capture_output=True)
        total_s = time.perf_counter() - t0
        out = np.fromfile(tmp / "out.bin", "<f8").reshape(runs, 4)
    r = {"runs": runs, "threads": threads, "total_s": total_s}
    if campaign is not None:  # a second implementation of the same runs
        settle = np.where(out[:, 3] < 0, np.nan, out[:, 3])
        theirs = campaign["detumble_time_s"]
        r["settling_times_equal"] = int(np.sum((settle == theirs)
                                               | (np.isnan(settle) & np.isnan(theirs))))
        rate = np.linalg.norm(out[:, :3], axis=1)
        r["final_rate_max_relative_difference"] = float(
            np.max(np.abs(rate / campaign["final_body_rate_rad_s"] - 1)))
    return r


@functools.cache
def _minimal_inputs(field: str, runs: int):
    """(WORLD.bin, INITIAL.bin) of ``minimal_bdot.c`` as little-endian float64 arrays: the
    case's parameters and adcskit's orbit and field at the RK4 stage times, and the initial
    rates of the campaign's runs (the same for every round)."""
    import jax

    from adcskit.scenario import realise, scenario_from_dict
    from adcskit.simulate import prepare

    base = scenario_from_dict(scenario_dict(field, dispersed=True))
    assert np.count_nonzero(base.inertia - np.diag(np.diag(base.inertia))) == 0  # as the C
    prep = prepare(realise(base, 0))
    sim, bdot = base.simulation, base.fsw.bdot
    n_steps = round(base.duration_s / sim.step_s)
    t = np.arange(2 * n_steps + 1) * (sim.step_s / 2)
    env = jax.vmap(lambda t: prep.model.environment(prep.eph, t))(t)
    world = np.concatenate([np.asarray(env["b_eci"]), np.asarray(env["r_eci"])], 1)
    header = [sim.step_s, n_steps, round(sim.log_interval_s / sim.step_s),
              round(base.fsw.period_s / sim.step_s), *np.diag(base.inertia), bdot.gain,
              bdot.cutoff_rad_s, base.fsw.period_s,
              float(np.max(base.actuators.magnetorquer.max_dipole_am2)),  # one for all axes
              3.986004418e14, base.metrics.detumble_threshold_rad_s]
    w0 = np.array([realise(base, base.simulation.seed + k).initial.w_bn_body_rad_s
                   for k in range(runs)])
    return np.concatenate([header, world.ravel()]).astype("<f8"), w0.astype("<f8")


def one_round(a, field: str) -> dict:
    """Basilisk and adcskit measured back to back (seconds apart), and their ratios."""
    r = {"basilisk": basilisk(a.bsk_python, field, a.reps),
         "adcskit_single": adcskit_single(field, a.reps)}
    bsk = r["basilisk"]["exec_s"]
    r["single_speedup"] = bsk / r["adcskit_single"]["exec_s"]
    if a.campaign_runs:
        keep = ("detumble_time_s", "final_body_rate_rad_s")
        camp = adcskit_campaign(field, a.campaign_runs, a.chunk, keep)
        minimal = minimal_model(field, a.campaign_runs, camp)
        r["adcskit_campaign"] = {k: v for k, v in camp.items() if k not in keep}
        r["campaign_throughput_ratio"] = a.campaign_runs * bsk / camp["total_s"]
        if minimal:
            r["minimal_model"] = minimal
            r["campaign_over_minimal"] = camp["total_s"] / minimal["total_s"]
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bsk-python", default=str(HERE / ".bsk-venv" / "bin" / "python"))
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3,
                    help="paired rounds per field (Basilisk, single run, campaign)")
    ap.add_argument("--batch", type=int, default=100)
    ap.add_argument("--campaign-runs", type=int, default=1000)
    ap.add_argument("--chunk", type=int, default=250)
    ap.add_argument("--fields", nargs="*", default=["dipole", "wmm"])
    a = ap.parse_args()
    results = {}
    for field in a.fields:
        rounds = [one_round(a, field) for _ in range(a.rounds)]
        r = {"rounds": rounds, "adcskit_batch": adcskit_batch(field, a.batch)}
        bsk = float(np.median([x["basilisk"]["exec_s"] for x in rounds]))
        r["batch_throughput_ratio"] = a.batch * bsk / r["adcskit_batch"]["total_s"]
        for key in ("single_speedup", "campaign_throughput_ratio", "campaign_over_minimal"):
            if key in rounds[0]:
                r[key] = float(np.median([x[key] for x in rounds]))
        results[field] = r
        print(json.dumps({field: r}, indent=1), flush=True)
    out = HERE / "results"
    out.mkdir(exist_ok=True)
    (out / "vs_basilisk.json").write_text(json.dumps(results, indent=1) + "\n")
    nan = float("nan")
    print("\nround  field   basilisk exec  adcskit single  speedup  campaign  ratio  "
          "minimal model  campaign/minimal")
    for field, r in results.items():
        for k, x in enumerate(r["rounds"], 1):
            camp = x.get("adcskit_campaign", {}).get("total_s", nan)
            print(f"{k:5d}  {field:7s} {x['basilisk']['exec_s']:10.3f} s "
                  f"{x['adcskit_single']['exec_s']:11.3f} s {x['single_speedup']:8.1f}x "
                  f"{camp:7.2f} s {x.get('campaign_throughput_ratio', nan):5.1f}x "
                  f"{x.get('minimal_model', {}).get('total_s', nan):10.2f} s "
                  f"{x.get('campaign_over_minimal', nan):12.2f}")
        print(f"median {field:7s} single {r['single_speedup']:.1f}x, campaign "
              f"{r.get('campaign_throughput_ratio', nan):.1f}x and "
              f"{r.get('campaign_over_minimal', nan):.2f}x the minimal model, "
              f"{a.batch}-run batch {r['batch_throughput_ratio']:.1f}x")


if __name__ == "__main__":
    sys.exit(main())
