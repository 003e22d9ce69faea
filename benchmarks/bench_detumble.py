"""Time the Compass-1 ideal detumble (one orbit, RK4 at 0.1 s, B-dot at 2 Hz).

Prints one JSON line: compile time, wall time of the compiled run (best of --repeat),
microseconds per integration step, and, with --batch N, the same for N runs under vmap.

    .venv/bin/python benchmarks/bench_detumble.py [--repeat 5] [--batch 100]
"""

import argparse
import json
import time

import jax

from adcskit import simulate


def time_single(prep, repeat):
    state = prep.initial_state(0)
    _, _, compile_s, _ = simulate.execute(prep, state)
    walls = [simulate.execute(prep, state)[3] for _ in range(repeat)]
    return compile_s, min(walls)


def time_batch(prep, n):
    state = simulate.stack_states([prep.initial_state(k) for k in range(n)])
    _, _, compile_s, wall_s = simulate.execute(prep, state, in_axes=(None, None))
    return compile_s, wall_s


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="compass1-detumble-ideal")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--batch", type=int, default=0, help="also time N runs under vmap")
    args = ap.parse_args()
    t0 = time.perf_counter()
    prep = simulate.prepare(args.scenario)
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
