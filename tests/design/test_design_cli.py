"""``adcskit design``: one JSON object with --json, plots written, bad input exits 2."""

import json
import subprocess
import sys

import pytest


def cli(*args):
    return subprocess.run([sys.executable, "-m", "adcskit.cli", "design", *args],
                          capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("args, key, value, rel", [
    (["bdot-gain", "--preset", "compass1"], "c_bound", 3409.4, 1e-4),
    (["bdot-gain", "--preset", "microsat-stowed"], "k_w", 0.0363, 2e-3),
    (["disturbance-budget"], "total_nm", 5.95e-7, 1e-2),
    (["sun-coverage"], "fov_gapless_deg", 54.73, 1e-3),
    (["lqr", "--preset", "compass1"], "max_multiplier_abs", 0.0684, 2e-2),
])
def test_json_values(args, key, value, rel):
    proc = cli(*args, "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)  # one JSON object, nothing else
    assert out[key] == pytest.approx(value, rel=rel)


def test_lqr_keys_and_gain_file(tmp_path):
    out = json.loads(cli("lqr", "--preset", "compass1", "--json").stdout)
    assert {"K", "G_avg", "floquet_multipliers", "max_multiplier_abs", "G_avg_igrf"} <= set(out)
    assert len(out["K"]) == 3 and len(out["K"][0]) == 6
    assert all(len(pair) == 2 for pair in out["floquet_multipliers"])
    gain = tmp_path / "k.json"
    gain.write_text(json.dumps([[-13, 0, 0, -11000, 0, 5820], [0, -22, 0, 0, -9720, 0],
                                [0, 0, -6, 1535, 0, -15070]]))
    out = json.loads(cli("lqr", "--preset", "compass1", "--gain", str(gain), "--json").stdout)
    assert out["max_multiplier_abs"] == pytest.approx(0.2892, rel=0.03)


def test_plots_are_written(tmp_path):
    for tool, extra in (("gg-stability", ["--preset", "compass1"]),
                        ("floquet-sweep", ["--preset", "compass1", "--points", "12"])):
        png = tmp_path / f"{tool}.png"
        proc = cli(tool, *extra, "--plot", str(png), "--json")
        assert proc.returncode == 0, proc.stderr
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_table_output_reads_well():
    proc = cli("gg-stability", "--preset", "compass1")
    assert proc.returncode == 0 and "region" in proc.stdout and "A" in proc.stdout


@pytest.mark.parametrize("args, field", [
    (["lqr", "--preset", "compass1", "--q", "0"], "--q"),
    (["lqr", "--preset", "compass1", "--q", "-5"], "--q"),
    (["pole-placement", "--preset", "microsat", "--poles", ""], "--poles"),
    (["pole-placement", "--preset", "microsat", "--poles", "-0.1,-0.2"], "--poles"),
    (["bdot-gain", "--preset", "nosuch"], "--preset"),
    (["lqr", "--preset", "compass1", "--q", "nan"], "--q nan: expected a finite number"),
    (["lqr", "--preset", "microsat", "--gain", "/dev/zero"], "--gain '/dev/zero': larger"),
    (["floquet-sweep", "--preset", "compass1", "--points", "0"], "--points 0"),
    (["gg-stability", "--preset", "compass1", "--plot", "/no/such/folder/x.png"],
     "--plot '/no/such/folder/x.png': no folder"),
    (["disturbance-budget", "--altitude-km", "inf"], "--altitude-km inf"),
    (["bdot-gain", "--preset", "compass1", "--file", "x.toml"], "not both"),
    (["pole-placement", "--preset", "microsat", "--poles", "nan,-0.1"], "finite poles"),
])
def test_bad_input_exits_2_with_one_line(args, field):
    proc = cli(*args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in proc.stderr


def test_non_positive_definite_inertia_from_a_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('epoch_utc = "2005-11-14T00:00:00Z"\n[spacecraft]\n'
                   'inertia_kg_m2 = [1e-3, -2e-3, 1e-3]\n[orbit]\nmodel = "kepler"\n'
                   'semi_major_axis_km = 7000\neccentricity = 0\ninclination_deg = 98\n'
                   'raan_deg = 0\narg_perigee_deg = 0\ntrue_anomaly_deg = 0\n'
                   '[simulation]\nduration_s = 10\n')
    proc = cli("gg-stability", "--file", str(bad))
    assert proc.returncode == 2 and "spacecraft.inertia_kg_m2" in proc.stderr


def test_sensor_accuracy_orders_of_table_6(tmp_path):
    """Pareschi Table 6: magnetometer 0.0089 deg, Sun sensor 0.31 deg, Earth sensor 1.13 deg
    (E[phi]); a 600 s run here (the preset runs three orbits: 0.013, 0.37, 1.27 deg)."""
    from adcskit.scenario import load_scenario, scenario_from_dict

    data = load_scenario("microsat-sensor-accuracy").model_dump()
    data["simulation"].update(duration_orbits=None, duration_s=600.0)
    short = tmp_path / "short.toml"
    from adcskit.scenario import to_toml

    short.write_text(to_toml(scenario_from_dict(data)))
    out = json.loads(cli("sensor-accuracy", "--file", str(short), "--json").stdout)
    assert 0.003 < out["magnetometer"]["mean_deg"] < 0.03
    assert 0.1 < out["sun_sensor"]["mean_deg"] < 1.0
    assert 0.5 < out["earth_sensor"]["mean_deg"] < 3.0
    weights = [out[k]["suggested_weight"] for k in ("magnetometer", "sun_sensor", "earth_sensor")]
    assert weights[0] > weights[1] > weights[2] and sum(weights) == pytest.approx(1.0)
