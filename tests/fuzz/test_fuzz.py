"""Fuzzing: random mutations of every field of several presets, and random values of every
option of the command line. Whatever the input: exit status 0 or 2 (1 only for a run reported
as diverged), at most one line on stderr, no ``.part`` file left, nothing written outside
``--out``. ``ADCSKIT_FUZZ_EXAMPLES=N`` runs N examples of each (the suite runs a few dozen)."""

import contextlib
import io
import json
import math
import os
import tempfile
import tomllib
from pathlib import Path

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from adcskit.cli import app
from adcskit.scenario import ScenarioError, load_scenario, scenario_from_dict, to_toml

EXAMPLES = int(os.environ.get("ADCSKIT_FUZZ_EXAMPLES", "0"))
PRESETS = ["compass1-detumble-ideal", "compass1-lqr-disturbed", "compass1-passive",
           "microsat-mission", "microsat-sensor-accuracy"]
DATA = {name: tomllib.loads(to_toml(load_scenario(name))) for name in PRESETS}
SHORT = {"base": "compass1-passive", "name": "fuzz",
         "simulation": {"step_s": 0.1, "duration_s": 20.0, "log_interval_s": 5.0}}


def leaves(table, prefix=()):
    for key, value in table.items():
        if isinstance(value, dict) and key != "dispersions":
            yield from leaves(value, prefix + (key,))
        else:
            yield prefix + (key,)


PATHS = sorted({(name, path) for name, d in DATA.items() for path in leaves(d)})
BAD_VALUES = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 1e300, -1e300, 1e-300,
                     0, -1, 2**63, 2**70, True, "300", "", "\u0000", "nan", [], [math.nan] * 3,
                     [1.0] * 4, [[0.0] * 3] * 3, {"a": 1}, [[[[]]]]]),
    st.floats(allow_nan=True, allow_infinity=True), st.integers(),
    st.text(max_size=20), st.lists(st.floats(), max_size=5))


def mutated(name, path, value):
    data = json.loads(json.dumps(DATA[name]))  # a deep copy
    table = data
    for key in path[:-1]:
        table = table[key]
    table[path[-1]] = value
    return data


def fuzz_settings(default: int):
    return settings(max_examples=EXAMPLES or default, deadline=None, derandomize=not EXAMPLES,
                    suppress_health_check=[HealthCheck.too_slow])


COUNTS = {"accepted": 0, "refused": 0, "status": {}}


@fuzz_settings(1000)
@given(st.sampled_from(PATHS), BAD_VALUES)
def test_every_field_refuses_bad_values_in_one_line(path, value):
    name, field = path
    try:
        sc = scenario_from_dict(mutated(name, field, value))
    except ScenarioError as exc:
        COUNTS["refused"] += 1
        message = str(exc)
        assert "\n" not in message and len(message) < 600 and message.strip()
        return
    COUNTS["accepted"] += 1
    # what loads is sound: finite, and written back as TOML that loads to the same scenario
    assert scenario_from_dict(tomllib.loads(to_toml(sc))) == sc


TOKENS = ["nan", "inf", "-1", "0", "1", "2", "1e9", "abc", "", "\u0000x", "9223372036854775808",
          "/dev/zero", "/dev/full", "/nonexistent/x", "x.png"]
SCENARIOS = ["short.toml", "bad.toml", "binary.toml", "/dev/zero", "nope", "compass1", "out"]
COMMANDS = {
    "run": (["SCENARIO"], {"--out": ["out"], "--seed": TOKENS, "-q": None}),
    "show": (["SCENARIO"], {}),
    "campaign": (["SCENARIO"], {"--runs": ["1", "2", "0", "-1", "1e9", "abc"],
                                "--chunk": ["1", "2", "0", "abc"], "--out": ["out"],
                                "--executor": ["local", "bogus"],
                                "--workers": ["1", "0", "-1", "abc"], "--resume": None,
                                "-q": None}),
    "presets": ([], {}),
    "validate": ([], {"--only": ["no-such-row", ""]}),
    "design lqr": ([], {"--preset": ["compass1", "microsat", "nope"], "--file": SCENARIOS,
                        "--q": TOKENS, "--k1": TOKENS, "--k2": TOKENS, "--gain": SCENARIOS,
                        "--json": None}),
    "design floquet-sweep": ([], {"--preset": ["compass1"], "--q-min": TOKENS,
                                  "--q-max": TOKENS, "--points": ["0", "1", "2", "3", "abc"],
                                  "--plot": TOKENS, "--json": None}),
    "design gg-stability": ([], {"--preset": ["compass1", "microsat"], "--file": SCENARIOS,
                                 "--plot": TOKENS + ["out/gg.png"], "--json": None}),
    "design bdot-gain": ([], {"--preset": ["compass1", "nope"], "--file": SCENARIOS}),
    "design pole-placement": ([], {"--preset": ["microsat"], "--poles": TOKENS + ["-0.1,-0.2"]}),
    "design disturbance-budget": ([], {"--altitude-km": TOKENS, "--side-m": TOKENS}),
    "design sun-coverage": ([], {"--fov-half-deg": TOKENS, "--altitude-km": TOKENS}),
    "design dipole-field": ([], {"--date": TOKENS + ["2005-01-01", "1500-01-01"]}),
    "design magnetorquer": ([], {"--json": None}),
}


@st.composite
def command_lines(draw):
    command = draw(st.sampled_from(sorted(COMMANDS)))
    positional, options = COMMANDS[command]
    args = command.split() + [draw(st.sampled_from(SCENARIOS)) for _ in positional]
    for option in draw(st.lists(st.sampled_from(sorted(options)), unique=True, max_size=4)) \
            if options else []:
        args.append(option)
        if options[option] is not None:
            args.append(draw(st.sampled_from(options[option])))
    if "--out" in options and "--out" not in args:
        args += ["--out", "out"]
    if command == "validate" and "--only" not in args:
        args += ["--only", "no-such-row"]  # the whole validation takes minutes
    if "--workers" in options and "--workers" not in args:
        args += ["--workers", "1"]  # not the CPU count: spawned processes cost seconds each
    return args


def invoke(args) -> tuple[int, str]:
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            app(args)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
        else:
            code = 0
    return code, err.getvalue()


def files_under(folder: Path) -> set[Path]:
    return {p.relative_to(folder) for p in folder.rglob("*") if p.is_file()}


@fuzz_settings(30)
@given(command_lines())
@example(["run", "short.toml", "--out", "out", "-q"])  # a real run, written and checked
@example(["run", "short.toml", "--out", "/dev/full"])
@example(["show", "binary.toml"])
@example(["design", "dipole-field", "--date", "1500-01-01"])  # found by a longer fuzz run
@example(["design", "gg-stability", "--plot", "nan", "--preset", "compass1"])
@example(["design", "lqr", "--k1", "1e9", "--file", "short.toml"])
def test_every_option_gives_status_0_or_2_and_one_line(args):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "short.toml").write_text(to_toml(scenario_from_dict(SHORT)))
        (folder / "bad.toml").write_text('base = "compass1-passive"\n[simulation]\nstep_s = nan\n')
        (folder / "binary.toml").write_bytes(bytes(range(256)) * 8)
        before = files_under(folder)
        cwd = os.getcwd()
        os.chdir(folder)
        try:
            code, stderr = invoke(args)
        finally:
            os.chdir(cwd)
        COUNTS["status"][code] = COUNTS["status"].get(code, 0) + 1
        lines = stderr.splitlines()
        summary = folder / "out" / "summary.json"
        diverged = code == 1 and summary.exists() and json.loads(summary.read_text()).get(
            "diverged") is True
        assert code in (0, 2) or diverged, (args, code, stderr)
        assert len(lines) <= 1, (args, stderr)
        new = files_under(folder) - before
        assert not [p for p in new if ".part" in p.name], (args, new)
        asked = {Path(v) for k, v in zip(args, args[1:], strict=False) if k == "--plot"}
        assert not [p for p in new if p.parts[0] != "out" and p not in asked], (args, new)
