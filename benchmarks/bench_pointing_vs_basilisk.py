"""adcskit against Basilisk on three-axis pointing with three reaction wheels, timed in one
invocation.

The case of ``basilisk_pointing.py`` and ``pointing_vs_basilisk.py`` run for one orbit of the
3U's 520 km orbit (5700 s = 57,000 RK4 steps of 0.1 s): I = diag(0.033, 0.034, 0.007) kg m^2,
three orthogonal wheels (1e-5 kg m^2, 2 mN m, 6000 rpm), 20 deg off an inertial target,
rotational dynamics only, flight software at 0.5 s. Basilisk: ReactionWheelStateEffector,
simpleNav (ideal), inertial3D, attTrackingError, mrpFeedback, rwMotorTorque; adcskit: the
pointing controller on the true attitude (the same work), and a second adcskit row that does
more: a MEMS gyro and a star tracker sampled at 2 Hz and the MEKF feeding the controller.

Figures: Basilisk's ExecuteSimulation time only (imports and set-up excluded, which favours
it), best of --reps; adcskit's compiled execution, best of --reps (compile time apart); a
--campaign-runs campaign of dispersed initial rates through ``run_campaign`` with one worker
process per core, everything included (start-up, compilation, metrics, files, report), as a
throughput ratio against Basilisk's serial single run. And the wait a user has: the wall time
of a whole process, Basilisk's script (its imports, set-up and run; it writes nothing) against
``adcskit run`` on the same case in a fresh Python: cold (an empty compilation cache of its
own), warm (the second process, the cache filled), both writing results.nc, summary.json,
plots and report.html, and warm with ``--no-plots --no-report`` (results.nc and summary.json
only), best of --reps for Basilisk.

    .venv/bin/python benchmarks/bench_pointing_vs_basilisk.py [--campaign-runs 1000]

Prints one table and writes benchmarks/results/pointing_vs_basilisk_timing.json.
"""

import argparse
import copy
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_vs_basilisk import timed_campaign  # noqa: E402
from pointing_vs_basilisk import scenario_dict as validation_case  # noqa: E402

DURATION_S = 5700.0


def scenario_dict(variant: str, dispersed: bool = False) -> dict:
    """The validation case for one orbit; ``variant`` "ideal" (true attitude, as Basilisk's
    simpleNav) or "mekf" (gyro + star tracker + MEKF feeding the controller)."""
    d = copy.deepcopy(validation_case())
    d["name"] = f"bench-pointing-{variant}"
    d["simulation"].update(duration_s=DURATION_S, log_interval_s=10.0)
    if variant == "mekf":
        d["sensors"] = {
            "gyro": {"arw_deg_per_sqrt_h": 0.15, "bias_instability_deg_per_h": 3.0},
            "star_tracker": {"rate_hz": 2.0, "boresight": [0.0, 0.0, 1.0],
                             "cross_boresight_sigma_arcsec": 10.0,
                             "about_boresight_sigma_arcsec": 70.0}}
        d["fsw"]["estimator"] = "mekf"
        d["fsw"]["mekf"] = {"measurements": ["star_tracker"]}  # feeds the controller
    if dispersed:
        d["dispersions"] = {"initial.w_bn_body_rad_s": {
            "distribution": "uniform", "low": -0.01, "high": 0.01, "apply": "set"}}
    return d


def basilisk(python: str, reps: int) -> dict:
    runs, walls = [], []
    for _ in range(reps):
        t0 = time.perf_counter()
        out = subprocess.run([python, str(HERE / "basilisk_pointing.py"), "--duration-s",
                              str(DURATION_S), "--timing"], capture_output=True, text=True,
                             check=True)
        walls.append(time.perf_counter() - t0)
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return {"exec_s": min(r["exec_s"] for r in runs), "exec_s_all": [r["exec_s"] for r in runs],
            "process_s": min(walls), "process_s_all": walls,
            "final_error_deg": runs[0]["final_error_deg"]}


def adcskit_process(variant: str) -> dict:
    """Wall time of whole ``adcskit run`` processes on the case (written as a TOML file): cold
    (an empty compilation cache), warm (the same cache, the next process), and warm with
    ``--no-plots --no-report``."""
    from adcskit.scenario import scenario_from_dict, to_toml

    with tempfile.TemporaryDirectory(prefix="adcskit-bench-") as tmp:
        toml = Path(tmp) / f"{variant}.toml"
        toml.write_text(to_toml(scenario_from_dict(scenario_dict(variant))))
        env = {**os.environ, "ADCSKIT_CACHE_DIR": str(Path(tmp) / "cache")}

        def process(*flags):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "adcskit", "run", str(toml), "-q", "-o",
                            str(Path(tmp) / "out"), *flags], env=env, check=True,
                           capture_output=True)
            return time.perf_counter() - t0

        return {"cold_s": process(), "warm_s": process(),
                "warm_no_plots_s": process("--no-plots", "--no-report")}


def adcskit_single(variant: str, reps: int) -> dict:
    from adcskit.scenario import scenario_from_dict
    from adcskit.simulate import execute, prepare

    prep = prepare(scenario_from_dict(scenario_dict(variant)))
    state = prep.initial_state(0)
    times, compile_s, logs = [], None, None
    for _ in range(reps + 1):
        _, logs, c, wall = execute(prep, state)
        compile_s = c if compile_s is None else compile_s
        times.append(wall)
    return {"exec_s": min(times[1:]), "compile_s": compile_s,
            "final_error_deg": float(logs["attitude_error_deg"][-1])}


def adcskit_campaign(variant: str, runs: int, chunk: int) -> dict:
    from adcskit.scenario import scenario_from_dict

    return timed_campaign(scenario_from_dict(scenario_dict(variant, dispersed=True)), runs, chunk)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bsk-python", default=str(HERE / ".bsk-venv" / "bin" / "python"))
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--campaign-runs", type=int, default=1000)
    ap.add_argument("--chunk", type=int, default=250)
    ap.add_argument("--variants", nargs="*", default=["ideal", "mekf"])
    args = ap.parse_args()
    bsk = basilisk(args.bsk_python, args.reps)
    out = {"basilisk": bsk, "duration_s": DURATION_S}
    for variant in args.variants:
        single = adcskit_single(variant, args.reps)
        row = {"single": single, "single_speedup": bsk["exec_s"] / single["exec_s"],
               "process": adcskit_process(variant)}
        if args.campaign_runs:
            camp = adcskit_campaign(variant, args.campaign_runs, args.chunk)
            row["campaign"] = camp
            row["campaign_throughput_ratio"] = (bsk["exec_s"] * camp["runs"]) / camp["total_s"]
        out[variant] = row
    print(json.dumps(out, indent=1))
    print(f"\nBasilisk exec {bsk['exec_s']:.3f} s (final error {bsk['final_error_deg']:.2g} deg), "
          f"its whole process {bsk['process_s']:.2f} s")
    print("variant  adcskit single  speedup  campaign             ratio")
    for variant in args.variants:
        r = out[variant]
        camp = (f"{r['campaign']['total_s']:7.1f} s / {r['campaign']['runs']}"
                if "campaign" in r else "-")
        ratio = f"{r['campaign_throughput_ratio']:6.1f}x" if "campaign" in r else "-"
        print(f"{variant:7s}  {r['single']['exec_s']:10.3f} s  {r['single_speedup']:6.1f}x  "
              f"{camp:>18s}  {ratio}")
    print("variant  process: cold      warm      warm, no plots/report   Basilisk's process")
    for variant in args.variants:
        p = out[variant]["process"]
        print(f"{variant:7s}  {p['cold_s']:10.2f} s  {p['warm_s']:6.2f} s  "
              f"{p['warm_no_plots_s']:10.2f} s  {bsk['process_s']:20.2f} s")
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "pointing_vs_basilisk_timing.json").write_text(
        json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    sys.exit(main())
