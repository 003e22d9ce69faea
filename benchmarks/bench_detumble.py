"""Time the Compass-1 ideal detumble (one orbit, RK4 at 0.1 s, B-dot at 2 Hz).

Prints one JSON line: compile time, wall time of the compiled run (best of --repeat),
microseconds per integration step, and, with --batch N, the same for N runs under vmap.

    .venv/bin/python benchmarks/bench_detumble.py [--repeat 5] [--batch 100]
"""

import argparse
import json
import time

import jax

import adcskit  # noqa: F401  (float64)
from adcskit import sim
from adcskit.assemble import initial_state


def time_single(prep, repeat):
    state = initial_state(prep.model, prep.scenario, jax.random.PRNGKey(0))
    fn = sim._segment_fn(prep.segment_logs)
    _, _, compile_s, _ = sim._execute(prep, state, fn)
    walls = [sim._execute(prep, state, fn)[3] for _ in range(repeat)]
    return compile_s, min(walls)


def time_batch(prep, n):
    keys = jax.vmap(jax.random.PRNGKey)(jax.numpy.arange(n))
    state = jax.vmap(lambda k: initial_state(prep.model, prep.scenario, k))(keys)
    seg = prep.segment_logs
    fn = jax.jit(jax.vmap(lambda m, s, e: m.segment(s, e, seg), in_axes=(None, 0, None)))
    _, _, compile_s, wall_s = sim._execute(prep, state, fn)
    return compile_s, wall_s


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="compass1-detumble-ideal")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--batch", type=int, default=0, help="also time N runs under vmap")
    args = ap.parse_args()
    t0 = time.perf_counter()
    prep = sim.prepare(args.scenario)
    ephemeris_s = time.perf_counter() - t0
    steps = round((prep.n_log - 1) * prep.scenario.simulation.log_interval_s
                  / prep.scenario.simulation.step_s)
    compile_s, wall_s = time_single(prep, args.repeat)
    out = {
        "scenario": args.scenario, "integration_steps": steps,
        "ephemeris_s": round(ephemeris_s, 3), "compile_s": round(compile_s, 3),
        "wall_s": round(wall_s, 4), "us_per_step": round(wall_s / steps * 1e6, 3),
        "device": str(jax.devices()[0]),
    }
    if args.batch:
        bc, bw = time_batch(prep, args.batch)
        out.update({"batch_runs": args.batch, "batch_compile_s": round(bc, 3),
                    "batch_wall_s": round(bw, 3),
                    "batch_ms_per_run": round(bw / args.batch * 1e3, 3)})
    print(json.dumps(out))


if __name__ == "__main__":
    main()
