"""The edit-run loop a user waits through, against its targets:

- ``adcskit run cubesat-3u`` cold (an empty cache): at most 8 s of process wall time;
- the same after editing one gain (``fsw.pointing.natural_frequency_rad_s``), plots and
  report written: at most 3 s;
- the slowest preset's cold compilation: at most 5 s;
- ``import adcskit`` and ``adcskit --help``: at most 0.5 s each.

    .venv/bin/python benchmarks/bench_edit_run.py [--presets all | NAME ...] [--repeat N]
        [--readme benchmarks/README.md]

Every figure is a fresh process's (the CLI as a user starts it, a persistent cache of its
own in a temporary folder), with the breakdown of its wall time from summary.json's
``timing``; the CPU, its cores and the load are printed first and last. ``--repeat N``
measures the cold and the edited run N times each (a fresh cache for each cold one) and
reports the fastest, with the load of each. Compile times are measured with the persistent
cache off, each preset's loop traced (lowered) and compiled by XLA apart (in one process,
which shares nothing between presets: ``ProgramCache.forget`` and ``jax.clear_caches``
between them); ``--presets all`` measures every preset (minutes), the default the five with
the largest programs.

The breakdown table that follows the targets says, per stage, where the cold and the edited
run's wall time went (``other``: the process's start and exit, outside the stopwatch), and
the floor of the edited run (import + loop + results + writing, what no cache removes); with
``--readme PATH`` the tables replace the section between ``<!-- bench_edit_run -->`` and
``<!-- /bench_edit_run -->`` of that file.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HEAVY = ("cubesat-3u", "cubesat-3u-mekf", "cubesat-6u-target", "microsat-mission-full-plant",
         "compass1-lqr-outage")
#: what ``adcskit run`` imports beyond the standard library and adcskit itself
LIBRARIES = ("jax", "xarray", "h5netcdf", "scipy.special", "matplotlib.pyplot")
PARTS = ("import", "scenario", "ephemeris", "compile", "loop", "results", "metrics", "writing",
         "plots", "report")


def machine() -> str:
    model = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            model = next(line.split(":", 1)[1].strip() for line in f
                         if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    return f"{model}, {cores} cores available, load average {load} (1, 5, 15 min)"


def timed(args: list, env: dict) -> float:
    t0 = time.perf_counter()
    done = subprocess.run(args, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed: {done.stderr[-1000:]}")
    return wall


def cli_run(scenario: str, out: Path, env: dict) -> tuple[float, dict]:
    """(process wall time, summary.json's timing) of ``adcskit run scenario``."""
    wall = timed([sys.executable, "-m", "adcskit", "run", scenario, "--out", str(out), "-q"],
                 env)
    return wall, json.loads((out / "summary.json").read_text())["timing"]


def breakdown(timing: dict) -> str:
    parts = [f"{k} {timing[k + '_s']:.2f}" for k in PARTS if k + "_s" in timing]
    return ", ".join(parts) + (f" (compile cache: {timing.get('compile_cache')}"
                               f"{', untraced' if timing.get('compile_traced') is False else ''})")


COMPILE = """
import json, sys, time
import jax
from adcskit import simulate
from adcskit.scenario import load_scenario, realise
out = {}
for name in sys.argv[1:]:
    prep = simulate.prepare(realise(load_scenario(name)))
    state = prep.initial_state()
    fn = simulate.PROGRAMS.function(simulate._segment_fn, prep.segment_logs, None)
    t0 = time.perf_counter()
    lowered = fn.lower(prep.model, state, *simulate._segment_inputs(prep, 0))
    t1 = time.perf_counter()
    lowered.compile(compiler_options=simulate.PROGRAMS.options(False))
    out[name] = [t1 - t0, time.perf_counter() - t1]
    simulate.PROGRAMS.forget()
    jax.clear_caches()
print(json.dumps(out))
"""

#: the stages of the breakdown table, in order
STAGES = (*PARTS, "other")


def stages(wall: float, timing: dict) -> dict:
    """stage -> seconds of one run (``other``: the wall time outside the stopwatch's parts)."""
    parts = {k: timing.get(k + "_s", 0.0) for k in PARTS}
    return {**parts, "other": max(0.0, wall - sum(parts.values()))}


def fastest(label: str, measure, repeat: int) -> tuple[float, dict, list]:
    """(wall, timing, loads) of the fastest of ``repeat`` runs of ``measure(k)``."""
    best, loads = None, []
    for k in range(repeat):
        wall, timing = measure(k)
        loads.append(os.getloadavg()[0])
        print(f"  {label} #{k + 1}: {wall:.2f} s, load {loads[-1]:.2f}", flush=True)
        if best is None or wall < best[0]:
            best = (wall, timing)
    return best[0], best[1], loads


def breakdown_table(cold, warm) -> str:
    """The markdown table of the cold and the edited run's stages."""
    rows = ["| stage | cold run [s] | edited run [s] |", "|---|---|---|"]
    for k in STAGES:
        rows.append(f"| {k} | {cold[k]:.2f} | {warm[k]:.2f} |")
    rows.append(f"| process wall | {sum(cold.values()):.2f} | {sum(warm.values()):.2f} |")
    return "\n".join(rows)


def write_readme(path: Path, text: str) -> None:
    """Replace the section between the bench_edit_run markers of ``path`` with ``text``."""
    start, end = "<!-- bench_edit_run -->", "<!-- /bench_edit_run -->"
    page = path.read_text()
    if start not in page or end not in page:
        raise SystemExit(f"{path}: no {start} ... {end} section to replace")
    head, rest = page.split(start, 1)
    path.write_text(head + start + "\n" + text + "\n" + end + rest.split(end, 1)[1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="*", default=list(HEAVY),
                        help="presets whose cold compile is timed ('all': every preset)")
    parser.add_argument("--repeat", type=int, default=1,
                        help="cold and edited runs measured this many times (the fastest)")
    parser.add_argument("--readme", type=Path, default=None,
                        help="write the tables into this file's bench_edit_run section")
    args = parser.parse_args()
    before = machine()
    print(before)
    rows = []
    with tempfile.TemporaryDirectory(prefix="adcskit-bench-") as tmp:
        tmp = Path(tmp)
        edited = tmp / "edited.toml"
        edited.write_text('base = "cubesat-3u"\n[fsw.pointing]\nnatural_frequency_rad_s = 0.06\n')

        def cold_run(k):
            env = {**os.environ, "ADCSKIT_CACHE_DIR": str(tmp / f"cache{k}")}
            return cli_run("cubesat-3u", tmp / f"cold{k}", env)

        def warm_run(k):
            env = {**os.environ, "ADCSKIT_CACHE_DIR": str(tmp / "cache0")}
            return cli_run(str(edited), tmp / f"warm{k}", env)

        cold, cold_t, cold_loads = fastest("cold", cold_run, args.repeat)
        rows.append(("adcskit run cubesat-3u, cold (empty cache)", cold, 8.0, breakdown(cold_t)))
        warm, warm_t, warm_loads = fastest("edited", warm_run, args.repeat)
        rows.append(("adcskit run after editing one gain", warm, 3.0, breakdown(warm_t)))
        off = {**os.environ, "ADCSKIT_CACHE_DIR": "off"}
        imp = min(timed([sys.executable, "-c", "import adcskit"], off) for _ in range(3))
        rows.append(("import adcskit (best of 3)", imp, 0.5, ""))
        helps = min(timed([sys.executable, "-m", "adcskit", "--help"], off) for _ in range(3))
        rows.append(("adcskit --help (best of 3)", helps, 0.5, ""))
        libraries = min(timed([sys.executable, "-c", f"import {', '.join(LIBRARIES)}"], off)
                        for _ in range(3))
    from adcskit.scenario import preset_names

    names = preset_names() if args.presets == ["all"] else args.presets
    done = subprocess.run([sys.executable, "-c", COMPILE, *names], env=off,
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(done.stderr[-1000:])
    compiles = {k: tuple(v) for k, v in json.loads(done.stdout.splitlines()[-1]).items()}
    slowest = max(compiles, key=lambda k: sum(compiles[k]))
    rows.append((f"slowest cold compile ({slowest})", sum(compiles[slowest]), 5.0,
                 ", ".join(f"{k} {sum(v):.2f} (tracing {v[0]:.2f} + XLA {v[1]:.2f})"
                           for k, v in sorted(compiles.items(), key=lambda kv: -sum(kv[1])))))
    lines = [f"{'figure':48s} {'measured':>9s} {'target':>7s}  met  breakdown [s]"]
    for name, value, target, parts in rows:
        lines.append(f"{name:48s} {value:8.2f}s {target:6.1f}s  "
                     f"{'yes' if value <= target else 'NO ':3s}  {parts}")
    print("\n".join(lines))
    c, w = stages(cold, cold_t), stages(warm, warm_t)
    floor = sum(w[k] for k in ("import", "loop", "results", "writing"))
    table = breakdown_table(c, w)
    why = (f"The edited run's floor, what no cache removes (import, loop, results, writing): "
           f"{floor:.2f} s against the target of 3 s; its compile ({w['compile']:.2f} s) came "
           f"from XLA's cache ({warm_t.get('compile_cache')}), "
           + ("traced" if warm_t.get("compile_traced", True) else "untraced (its lowering kept)")
           + f"; its plots took {w['plots']:.2f} s. The libraries a run needs "
           f"({', '.join(LIBRARIES)}) take {libraries:.2f} s to import in a fresh process (best "
           f"of 3), and with the loop, the simulation itself ({w['loop']:.2f} s), that is "
           f"{libraries + w['loop']:.2f} s before the compiled program is loaded, a result "
           f"written or a figure drawn. The cold run's compile ({c['compile']:.2f} s) "
           "is the tracing and XLA's compilation of the loop (table below: XLA's share is the "
           "larger).")
    compile_rows = ["| preset | tracing [s] | XLA compile [s] | total [s] |", "|---|---|---|---|"]
    compile_rows += [f"| {k} | {v[0]:.2f} | {v[1]:.2f} | {sum(v):.2f} |"
                     for k, v in sorted(compiles.items(), key=lambda kv: -sum(kv[1]))]
    after = machine()
    print(table)
    print(why)
    print("\n".join(compile_rows))
    print(after)
    if args.readme is not None:
        loads = ", ".join(f"{x:.2f}" for x in cold_loads + warm_loads)
        end_load = after.split("load average ")[1]
        write_readme(args.readme, "\n".join([
            f"Measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on {before} "
            f"(1-minute load after each run: {loads}; at the end: {end_load}), fastest of "
            f"{args.repeat}:", "", "```", *lines, "```", "", table, "", why, "",
            *compile_rows]))


if __name__ == "__main__":
    main()
