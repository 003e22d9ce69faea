"""The edit-run loop: a scenario that differs from one run before only in numbers a user edits
(gains, inertia, noise levels, limits, initial state, dispersion values, seed, run length)
runs the program compiled for the first (``ProgramCache.last_compile`` says "memory" in the
same process, "hit" in another one sharing the persistent cache), and its result is the
edited scenario's: different from the first run's, bit for bit a fresh compilation's, and a
longer run's first samples are the shorter run's."""

import json
import os
import subprocess
import sys
import tomllib

import jax
import numpy as np
import pytest

from adcskit import simulate
from adcskit.scenario import load_scenario, scenario_from_dict, to_toml

#: five compilations of two of the largest loops (about a minute on two cores): left out of
#: ``make test-fast``
pytestmark = pytest.mark.slow


def scenario(name: str, duration_s: float, edits: dict):
    """Preset ``name`` run for ``duration_s`` with ``edits`` (dotted path -> value)."""
    data = tomllib.loads(to_toml(load_scenario(name)))
    data["simulation"].pop("duration_orbits", None)
    data["simulation"]["duration_s"] = duration_s
    for path, value in edits.items():
        table = data
        *parents, key = path.split(".")
        for p in parents:
            table = table.setdefault(p, {})
        table[key] = value
    return scenario_from_dict(data)


def run(sc):
    """(w_bn_body, where the program came from) of one run."""
    ds = simulate.run(sc)
    return ds["w_bn_body"].values, simulate.PROGRAMS.last_compile["source"]


#: one edit of each class of number, per preset, on a short run (the base's edits first)
CUBESAT_3U = ("cubesat-3u", 20.0, {"initial.w_bn_body_rad_s": [0.02, -0.01, 0.015]}, {
    "gain": {"fsw.bdot.gain": -50000.0},
    "inertia": {"spacecraft.inertia_kg_m2": [0.036, 0.034, 0.008]},
    "noise": {"sensors.magnetometer.noise_sigma_nt": 200.0},
    "limit": {"actuators.magnetorquer.max_dipole_am2": 0.05},
    "initial state": {"initial.w_bn_body_rad_s": [0.03, -0.01, 0.015]},
    "seed": {"simulation.seed": 7},
})
SPREAD = {"distribution": "uniform", "low": -0.2, "high": 0.2, "apply": "set"}
COMPASS1 = ("compass1-detumble", 20.0,
            {"dispersions": {"initial.w_bn_body_rad_s": SPREAD}}, {
                "gain": {"fsw.bdot.gain": -6000.0},
                "inertia": {"spacecraft.inertia_kg_m2": [2.2e-3, 2.1e-3, 1.9e-3]},
                "noise": {"sensors.magnetometer.noise_peak_nt": 80.0},
                "limit": {"actuators.magnetorquer.max_dipole_am2": 0.005},
                "dispersion": {"dispersions": {"initial.w_bn_body_rad_s": {**SPREAD,
                                                                           "high": 0.3}}},
                "seed": {"simulation.seed": 7},
            })


@pytest.mark.parametrize("case", [CUBESAT_3U, COMPASS1], ids=lambda c: c[0])
def test_an_edited_number_reuses_the_program_and_changes_the_result(case):
    name, duration, base_edits, edits = case
    simulate.PROGRAMS.forget()
    base, source = run(scenario(name, duration, base_edits))
    assert source == "off"  # compiled (the suite runs without the persistent cache)
    results = {}
    for kind, edit in edits.items():
        w, source = run(scenario(name, duration, {**base_edits, **edit}))
        assert source == "memory", kind
        assert w.shape == base.shape and not np.array_equal(w, base), kind
        results[kind] = w
    # a longer run: the same program, and its first samples are the shorter run's
    longer, source = run(scenario(name, 2.5 * duration, base_edits))
    assert source == "memory" and longer.shape[0] > base.shape[0]
    np.testing.assert_array_equal(longer[: base.shape[0]], base)
    # the reused program's result is a fresh compilation's, bit for bit
    simulate.PROGRAMS.forget()
    jax.clear_caches()
    fresh, source = run(scenario(name, duration, {**base_edits, **edits["gain"]}))
    assert source == "off"
    np.testing.assert_array_equal(fresh, results["gain"])


RUN = """
import json, sys
import numpy as np
sys.path.insert(0, {tests!r})
from test_edit_run import scenario, run
w, source = run(scenario("compass1-detumble-ideal", 20.0, json.loads(sys.argv[2])))
np.save(sys.argv[1], w)
print(json.dumps(source))
"""


def test_an_edited_gain_in_another_process_loads_the_program(tmp_path):
    """Two processes sharing a persistent cache: the second, with another B-dot gain, loads
    the first one's program (a hit), and its result is this process's compilation's."""
    env = {**os.environ, "ADCSKIT_CACHE_DIR": str(tmp_path / "cache")}
    code = RUN.format(tests=os.path.dirname(__file__))

    def process(out, edits):
        done = subprocess.run([sys.executable, "-c", code, str(out), json.dumps(edits)],
                              env=env, text=True, capture_output=True, timeout=600)
        assert done.returncode == 0, done.stderr[-2000:]
        return np.load(out), json.loads(done.stdout.splitlines()[-1])

    first, source = process(tmp_path / "a.npy", {})
    assert source == "miss"
    edit = {"fsw.bdot.gain": -2000.0}
    second, source = process(tmp_path / "b.npy", edit)
    assert source == "hit" and not np.array_equal(first, second)
    here, source = run(scenario("compass1-detumble-ideal", 20.0, edit))
    assert source == "off"
    np.testing.assert_array_equal(here, second)


#: scenario keys that are the loop's schedule (integration steps, rates, the log): structure
SCHEDULE = ("step_s", "period_s", "rate_hz", "log_interval_s", "ephemeris_step_s", "duration_s",
            "duration_orbits", "measurement_window_s", "map_step_deg")
#: numbers that size an array of the loop state
SIZES = ("latency_samples",)


def numbers(data, path=()):
    """(path, value) of every number (or list of numbers) of a scenario's dict."""
    if isinstance(data, dict):
        for k, v in data.items():
            yield from numbers(v, (*path, k))
    elif isinstance(data, list) and data and all(
            isinstance(x, int | float) and not isinstance(x, bool) for x in data):
        yield path, data
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from numbers(v, (*path, i))
    elif isinstance(data, int | float) and not isinstance(data, bool):
        yield path, data


@pytest.mark.parametrize("name", ["cubesat-3u", "compass1-detumble"])
def test_an_edited_number_changes_no_structure_but_a_switch_or_a_size(name):
    """Every number of the scenario but its schedule, nudged (x 1.01, an integer + 1), leaves
    the loop's pytree structure alone (so the compiled program is reused), unless it switches
    a model on from 0 or sizes an array: the rule of docs/architecture.md, for every
    component the preset has."""
    import copy

    from adcskit.build import build_model
    from adcskit.scenario import Scenario, ScenarioError

    data = load_scenario(name).model_dump(mode="json", exclude_none=True)
    structure = jax.tree_util.tree_structure(build_model(Scenario.model_validate(data)))
    changed, tried = [], 0
    for path, value in numbers(data):
        if path[-1] in SCHEDULE or path[0] in ("dispersions", "simulation"):
            continue

        def nudge(x):
            return x + 1 if isinstance(x, int) else x * 1.01

        edited = copy.deepcopy(data)
        table = edited
        for p in path[:-1]:
            table = table[p]
        table[path[-1]] = [nudge(x) for x in value] if isinstance(value, list) else nudge(value)
        try:
            model = build_model(Scenario.model_validate(edited))
        except (ScenarioError, ValueError):  # outside its range, or inconsistent
            continue
        tried += 1
        if jax.tree_util.tree_structure(model) != structure:
            changed.append((".".join(map(str, path)), value))
    assert tried > 40
    assert [p for p, v in changed if v != 0 and p.split(".")[-1] not in SIZES] == []


def _wait_for(predicate, proc, timeout_s=300.0):
    import time

    end = time.monotonic() + timeout_s
    while not predicate():
        assert proc.poll() is None, proc.stderr.read()[-2000:]
        assert time.monotonic() < end, "timed out"
        time.sleep(0.1)


def test_run_watch_reruns_an_edited_base_in_memory_and_survives_a_bad_edit(tmp_path):
    """``adcskit run FILE --watch``: an edit of the file's base re-runs the scenario in the same
    process on the program in memory, its results.nc equal to a fresh process's run of the
    edited files; a bad edit is one error line, writes nothing, and the watch goes on; Ctrl-C
    ends it with status 0; a preset is refused (exit 2)."""
    import signal

    import xarray as xr

    base, top, out = tmp_path / "base.toml", tmp_path / "s.toml", tmp_path / "out"
    base.write_text('base = "compass1-detumble-ideal"\n[fsw.bdot]\ngain = -3000.0\n')
    top.write_text('base = "base.toml"\n[simulation]\nduration_s = 60.0\n')
    args = [sys.executable, "-m", "adcskit", "run", "--out", str(out), "-q", "--no-plots",
            "--no-report"]
    proc = subprocess.Popen([*args, str(top), "--watch"], stderr=subprocess.PIPE, text=True)
    lines: list = []

    def summary():
        try:
            return json.loads((out / "summary.json").read_text())
        except (OSError, ValueError):
            return None

    try:
        _wait_for(lambda: summary() is not None, proc)
        first = summary()
        assert first["timing"]["compile_cache"] != "memory"
        base.write_text('base = "compass1-detumble-ideal"\n[fsw.bdot]\ngain = -2000.0\n')
        _wait_for(lambda: (summary() or {}).get("timing", {}).get("compile_cache") == "memory",
                  proc)
        edited, edited_summary = xr.load_dataset(out / "results.nc"), summary()
        top.write_text('base = "base.toml"\n[simulation]\nduration_s = "x"\n')
        _wait_for(lambda: "simulation.duration_s" in (lines.append(proc.stderr.readline()) or
                                                      lines[-1]), proc)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 0
    finally:
        proc.kill()
    assert lines[-1].startswith("error: simulation.duration_s = 'x'")
    assert edited_summary["final_body_rate_rad_s"] != first["final_body_rate_rad_s"]
    np.testing.assert_array_equal(xr.load_dataset(out / "results.nc")["q_bn"].values,
                                  edited["q_bn"].values)  # the bad edit wrote nothing
    top.write_text('base = "base.toml"\n[simulation]\nduration_s = 60.0\n')
    fresh = tmp_path / "fresh"
    done = subprocess.run([*args[:4], "--out", str(fresh), *args[6:], str(top)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    again = xr.load_dataset(fresh / "results.nc")
    for name in ("q_bn", "w_bn_body", "m_cmd"):
        np.testing.assert_array_equal(edited[name].values, again[name].values)
    refused = subprocess.run([*args, "compass1-detumble-ideal", "--watch"],
                             capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2 and refused.stderr.count("\n") == 1
    assert "--watch: 'compass1-detumble-ideal' is not a file" in refused.stderr
