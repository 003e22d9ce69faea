"""Runs per minute of one-orbit campaigns on the JAX device present (a GPU when there is one).

    .venv/bin/python benchmarks/bench_gpu.py [--runs 4096] [--chunk 0]

It installs nothing. On a machine with an NVIDIA GPU install JAX's CUDA wheels into the same
environment first (``pip install 'jax[cuda12]'``, the extra matching the driver); without one
JAX runs on the CPU and the figures are the CPU's. Two cases, each a batch of runs under
``jax.vmap`` through ``adcskit.run_batch``:

- ``bdot``: the B-dot detumble of ``bench_vs_basilisk.py`` (dipole field, dispersed initial
  rates), one orbit at 0.1 s;
- ``pointing``: ``cubesat-3u``'s nadir pointing on three wheels with ideal knowledge, dispersed
  initial attitude errors, one orbit.

``--chunk 0`` sizes the chunk for the device: the largest power of two whose logged signals
(runs x samples x signals x 8 bytes, measured from one run) fit in a quarter of the device
memory JAX reports (``memory_stats()['bytes_limit']``; 2 GiB where it reports none). The
first chunk compiles; the figure is the runs per minute of the chunks after it. Prints one
JSON line per case with the device's name.
"""

import argparse
import json
import sys
import time
from pathlib import Path

import jax

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_vs_basilisk import scenario_dict  # noqa: E402


def pointing_dict() -> dict:
    from adcskit.scenario import load_scenario

    d = load_scenario("cubesat-3u").model_dump(mode="json", exclude_none=True)
    d["fsw"]["controller"] = "pointing"
    d["fsw"]["estimator"] = "none"
    d["initial"].pop("euler_312_deg", None)
    d["initial"]["w_bn_body_rad_s"] = [0.0, 0.0, 0.0]
    d["simulation"].pop("duration_s", None)
    d["simulation"]["duration_orbits"] = 1.0
    d["dispersions"] = {"initial.q_bn": {"distribution": "uniform-attitude"}}
    return d


def device_bytes() -> int:
    stats = jax.devices()[0].memory_stats() or {}
    return int(stats.get("bytes_limit", 2 << 30))


def chunk_for(scenario, requested: int) -> int:
    from adcskit import run_batch

    if requested > 0:
        return requested
    one = run_batch(scenario, [0])
    per_run = sum(v.nbytes for v in one.data_vars.values())
    chunk = 1
    while 2 * chunk * per_run <= device_bytes() // 4:
        chunk *= 2
    return chunk


def runs_per_minute(case: str, runs: int, requested_chunk: int) -> dict:
    from adcskit import run_batch
    from adcskit.scenario import scenario_from_dict

    d = scenario_dict("dipole", dispersed=True) if case == "bdot" else pointing_dict()
    sc = scenario_from_dict(d)
    chunk = chunk_for(sc, requested_chunk)
    t0 = time.perf_counter()
    run_batch(sc, range(chunk))  # compiles
    first = time.perf_counter() - t0
    done, t1 = 0, time.perf_counter()
    while done < max(runs - chunk, chunk):
        run_batch(sc, range(chunk + done, 2 * chunk + done))
        done += chunk
    wall = time.perf_counter() - t1
    return {"case": case, "device": str(jax.devices()[0]), "platform": jax.default_backend(),
            "chunk": chunk, "runs_timed": done, "first_chunk_s": round(first, 2),
            "runs_per_minute": round(done / wall * 60.0, 1)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=4096)
    ap.add_argument("--chunk", type=int, default=0, help="0: sized for the device")
    ap.add_argument("--cases", nargs="*", default=["bdot", "pointing"])
    a = ap.parse_args()
    for case in a.cases:
        print(json.dumps(runs_per_minute(case, a.runs, a.chunk)), flush=True)


if __name__ == "__main__":
    main()
