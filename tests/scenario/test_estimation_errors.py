"""Bad star tracker, gyro and estimator input: one line naming the field, at load, exit 2."""

import subprocess
import sys
import tomllib

import numpy as np
import pytest

from adcskit.scenario import ScenarioError, load_scenario, scenario_from_dict, to_toml

BASE = "compass1-detumble-ideal"


def with_tables(extra: dict) -> dict:
    data = tomllib.loads(to_toml(load_scenario(BASE)))

    def merge(a, b):
        for k, v in b.items():
            if isinstance(v, dict) and isinstance(a.get(k), dict):
                merge(a[k], v)
            else:
                a[k] = v

    merge(data, extra)
    return data


CASES = {
    "zero boresight": ({"sensors": {"star_tracker": {"boresight": [0.0, 0.0, 0.0]}}},
                       "sensors.star_tracker.boresight", "zero vector"),
    "negative star tracker noise": (
        {"sensors": {"star_tracker": {"cross_boresight_sigma_arcsec": -5.0}}},
        "sensors.star_tracker.cross_boresight_sigma_arcsec", "greater than or equal to 0"),
    "negative rate random walk": (
        {"sensors": {"gyro": {"rrw_deg_per_h_per_sqrt_h": -0.1}}},
        "sensors.gyro.rrw_deg_per_h_per_sqrt_h", "greater than or equal to 0"),
    "star tracker rate off the step": (
        {"sensors": {"star_tracker": {"rate_hz": 3.0}}}, "sensors.star_tracker.rate_hz",
        "not a multiple of simulation.step_s"),
    "initial covariance not positive definite": (
        {"sensors": {"gyro": {}}, "fsw": {"estimator": "mekf", "mekf": {
            "initial_covariance": (-1e-6 * np.eye(6)).tolist()}}},
        "fsw.mekf.initial_covariance", "positive-definite"),
    "initial covariance not 6x6": (
        {"sensors": {"gyro": {}}, "fsw": {"estimator": "mekf", "mekf": {
            "initial_covariance": np.eye(3).tolist()}}},
        "fsw.mekf.initial_covariance", "expected a 6x6 matrix"),
    "negative initial sigma": (
        {"sensors": {"gyro": {}}, "fsw": {"estimator": "mekf", "mekf": {
            "initial_attitude_sigma_deg": -1.0}}},
        "fsw.mekf.initial_attitude_sigma_deg", "greater than or equal to 0.000000001"),
    "mekf without a gyro": ({"fsw": {"estimator": "mekf"}}, "fsw.estimator", "[sensors.gyro]"),
    "nothing to start from": (
        {"sensors": {"gyro": {}}, "fsw": {"estimator": "mekf"}}, "fsw.mekf.measurements",
        "expected the star tracker or two unit-vector sensors"),
    "gyro slower than the filter": (
        {"sensors": {"gyro": {"rate_hz": 0.5}}, "fsw": {"estimator": "mekf"}},
        "sensors.gyro.rate_hz", "flight-software rate"),
}


@pytest.mark.parametrize("case", CASES)
def test_library_error_names_the_field(case):
    extra, field, expected = CASES[case]
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(with_tables(extra))
    message = str(err.value)
    assert "\n" not in message and message.startswith(field) and expected in message, message


def write(tmp_path, data):
    from adcskit.scenario.loading import _write_table

    lines = []
    _write_table(data, [], lines)
    path = tmp_path / "bad.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_cli_exits_2_with_one_line(tmp_path):
    extra, field, expected = CASES["zero boresight"]
    proc = subprocess.run([sys.executable, "-m", "adcskit.cli", "run",
                           str(write(tmp_path, with_tables(extra))), "--out",
                           str(tmp_path / "o")], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {field}") and expected in lines[0]
    assert "Traceback" not in proc.stderr + proc.stdout
