"""Compile time of every preset's loop (the issue's target: at most 10 s each).

    .venv/bin/python benchmarks/bench_compile.py

Times the ahead-of-time compilation of one segment of each preset's loop, after its
ephemeris is built (printed apart). Presets whose loops have the same structure share one
compilation within a process (0.00 s after the first), as campaign chunks do.
"""

import time

from adcskit.scenario import load_scenario, preset_names, realise
from adcskit.simulate import compile_segment, prepare


def main():
    print(f"{'preset':34s} {'ephemeris [s]':>14s} {'compile [s]':>12s}")
    worst = 0.0
    for name in preset_names():
        t0 = time.perf_counter()
        prep = prepare(realise(load_scenario(name)))
        t1 = time.perf_counter()
        compile_segment(prep, prep.initial_state())
        t2 = time.perf_counter()
        worst = max(worst, t2 - t1)
        print(f"{name:34s} {t1 - t0:14.2f} {t2 - t1:12.2f}", flush=True)
    print(f"slowest compile: {worst:.2f} s")


if __name__ == "__main__":
    main()
