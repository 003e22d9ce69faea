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
    (["disturbance-budget", "--density-kg-m3", "6.2e-12"], "total_nm", 5.95e-7, 1e-2),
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
    (["field-maps", "--date", "2006-04"], "--date"),
    (["field-maps", "--date", "2050-01-01"], "--date"),
    (["field-maps", "--degree", "14"], "--degree"),
    (["field-maps", "--altitude-km", "-5"], "--altitude-km"),
    (["coil-driver", "--gbw-hz", "0"], "--gbw-hz"),
    (["coil-driver", "--u-in-v", "3"], "--u-in-v"),
    (["torsion-pendulum", "--field-ut", "nan"], "--field-ut"),
    (["torsion-pendulum", "--rel-field", "-0.1"], "--rel-field"),
    (["torsion-pendulum", "--wire-length-m", "0"], "--wire-length-m"),
    (["lqr", "--preset", "compass1", "--q", "nan"], "--q nan: expected a finite number"),
    (["lqr", "--preset", "microsat", "--gain", "/dev/zero"],
     "--gain '/dev/zero': a character device, not a regular file"),
    (["floquet-sweep", "--preset", "compass1", "--points", "0"], "--points 0"),
    (["gg-stability", "--preset", "compass1", "--plot", "/no/such/folder/x.png"],
     "--plot '/no/such/folder/x.png': no folder"),
    (["disturbance-budget", "--altitude-km", "inf"], "--altitude-km inf"),
    (["disturbance-budget", "--altitude-km", "1e300"], "--altitude-km 1e+300: expected at most"),
    (["disturbance-budget", "--side-m", "1e300"], "--side-m 1e+300: expected at most"),
    (["sun-coverage", "--altitude-km", "1e300"], "--altitude-km 1e+300: expected at most"),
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


@pytest.mark.parametrize("args, path, value, tol", [
    (["magnetometer"], ("effective_sensitivity_mv_per_g",), 828, 0.5),
    (["coil-driver"], ("table_4_6", "max_dipole_mam2"), 52.05, 0.005),
    (["field-maps", "--step-deg", "1"], ("extremes", "total", "max_g"), 0.47, 0.005),
])
def test_chapter_4_tools_json(args, path, value, tol):
    proc = cli(*args, "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    for key in path:
        out = out[key]
    assert abs(out - value) <= tol


def test_torsion_pendulum_recovers_the_dipole():
    proc = cli("torsion-pendulum", "--dipole-am2", "0.05", "--stiffness-nm-per-rad", "4e-6",
               "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["dipole_recovered_am2"] == pytest.approx(0.05, rel=1e-12)
    assert out["relative_error"] > 0.02  # at least the field's 2 %


def test_field_maps_and_coil_driver_write_pngs(tmp_path):
    proc = cli("field-maps", "--step-deg", "10", "--plot-dir", str(tmp_path / "maps"), "--json")
    assert proc.returncode == 0, proc.stderr
    names = sorted(p.name for p in (tmp_path / "maps").iterdir())
    assert names == ["field-down.png", "field-east.png", "field-north.png", "field-total.png"]
    png = tmp_path / "coil.png"
    assert cli("coil-driver", "--plot", str(png), "--json").returncode == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


CUBE3U_TOML = """epoch_utc = "2024-06-01T00:00:00Z"
[spacecraft]
inertia_kg_m2 = [0.033, 0.033, 0.0067]
[spacecraft.geometry]
preset = "box"
box_sides_m = [0.1, 0.1, 0.34]
[orbit]
model = "kepler"
semi_major_axis_km = 6898.137
eccentricity = 0.0
inclination_deg = 97.5
raan_deg = 0.0
arg_perigee_deg = 0.0
true_anomaly_deg = 0.0
[initial]
w_bn_body_rad_s = [0.1, -0.1, 0.1]
[simulation]
duration_s = 600.0
[fsw]
period_s = 0.5
[fsw.bdot]
cutoff_rad_s = 2.0
[actuators.magnetorquer]
max_dipole_am2 = [0.2, 0.2, 0.1]
"""


def _in_process(*args):
    from typer.testing import CliRunner

    from adcskit.design_cli import design_app

    res = CliRunner().invoke(design_app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


@pytest.fixture
def cube3u(tmp_path):
    path = tmp_path / "cube3u.toml"
    path.write_text(CUBE3U_TOML)
    return path


@pytest.mark.parametrize("tool", ["gg-stability", "linear-model", "bdot-gain", "magnetorquer",
                                  "disturbance-budget", "sun-coverage", "dipole-field"])
def test_every_design_tool_takes_file_and_preset(tool, cube3u):
    assert _in_process(tool, "--file", str(cube3u))
    assert _in_process(tool, "--preset", "compass1")


def test_design_tools_use_the_team_spacecraft(cube3u):
    from adcskit.calculators.sizing import dipole_field
    from adcskit.components import computed_gains
    from adcskit.scenario import load_scenario

    sc = load_scenario(cube3u)
    # the gain that `design bdot-gain` prints is the one a run computes (eq. 7.3)
    out = _in_process("bdot-gain", "--file", str(cube3u))
    assert out["gain_c"] == pytest.approx(computed_gains(sc)["fsw.bdot.gain"], rel=1e-12)
    assert out["m_max_am2"] == 0.1  # the weakest coil
    budget = _in_process("disturbance-budget", "--file", str(cube3u))
    a, b, c = 0.1, 0.1, 0.34  # the box's largest shadow sqrt((bc)^2 + (ca)^2 + (ab)^2)
    assert budget["projected_area_m2"] == pytest.approx(
        ((b * c) ** 2 + (c * a) ** 2 + (a * b) ** 2) ** 0.5, rel=1e-14)
    assert budget["altitude_km"] == pytest.approx(520.0, abs=1e-9)
    assert _in_process("sun-coverage", "--file", str(cube3u))["altitude_km"] == pytest.approx(
        520.0, abs=1e-9)
    import erfa

    field = _in_process("dipole-field", "--file", str(cube3u))
    assert field["b0_nt"] == dipole_field(sum(erfa.cal2jd(2024, 6, 1)))["b0_nt"]


def test_compass1_coil_current_at_its_dipole_is_the_driver_limit():
    """0.052 A m^2 / 2.082 m^2 = 25 mA, the coil driver's full scale (Gießelmann §4.1.7)."""
    out = _in_process("magnetorquer", "--preset", "compass1")
    assert out["spacecraft"]["current_at_max_dipole_ma"] == pytest.approx(25.0, rel=2e-3)
    # Table 3.5 assumes 600 km; the preset's orbit is at 693 km (Table 7.1)
    budget = _in_process("disturbance-budget", "--preset", "compass1", "--altitude-km", "600",
                         "--density-kg-m3", "6.2e-12")
    assert budget["total_nm"] == pytest.approx(5.95e-7, rel=1e-2)


def test_printed_values_carry_sign_and_unit():
    proc = cli("bdot-gain", "--preset", "compass1")
    assert "c_bound                        +3409.39 A m^2 s/T" in proc.stdout
    assert "gain_c                         -3409.39 A m^2 s/T (m = C dB/dt)" in proc.stdout


def test_knowledge_prints_a_right_handed_tracker_frame(tmp_path):
    """A boresight along +y once gave eigh's frame (x, z, y): det -1."""
    import numpy as np

    from adcskit.scenario.loading import _preset_text

    text = _preset_text("cubesat-3u").replace(
        "[sensors.star_tracker]", "[sensors.star_tracker]\nboresight = [0.0, 1.0, 0.0]", 1)
    text = "\n".join(line for line in text.splitlines()
                     if not line.startswith("boresight = [0.0, 0.8660254037844386"))
    path = tmp_path / "y-tracker.toml"
    path.write_text(text)
    out = _in_process("knowledge", "--file", str(path))["star_tracker"]
    axes = np.asarray(out["tracker_axes_body"])
    assert np.linalg.det(axes) == pytest.approx(1.0, abs=1e-12)
    assert np.abs(axes[2]) == pytest.approx([0.0, 1.0, 0.0], abs=1e-12)  # about the boresight


def test_pd_gains_says_an_axis_that_never_saturates(cube3u):
    """Kp_ii <= tau_max: no error saturates that axis; the output says none, not 180 deg."""
    import numpy as np

    from adcskit.scenario.loading import _preset_text

    path = cube3u.parent / "wheels.toml"
    path.write_text(_preset_text("cubesat-3u"))
    # cubesat-3u: Kp = 2 wn^2 diag(0.033, 0.034, 0.007), tau_max = 0.001 N m of its wheels
    out = _in_process("pd-gains", "--file", str(path), "--wn", "0.2", "--zeta", "0.7")
    kp = np.diag(out["kp_nm"])
    assert kp[2] < 0.001 < kp[0]
    assert out["saturation_error_deg"][2] is None
    assert out["saturation_error_deg"][0] == pytest.approx(
        np.degrees(2 * np.arcsin(0.001 / kp[0])), rel=1e-12)
    text = cli("pd-gains", "--file", str(path), "--wn", "0.2", "--zeta", "0.7").stdout
    line = next(x for x in text.splitlines() if x.startswith("saturation_error_deg"))
    assert ", none] (none: the torque stays below the wheels' limit at any error)" in line


def test_disturbance_budget_takes_the_runs_density_at_the_altitude():
    """Vallado's table at 693 km (compass1's orbit): rho = 1.454e-13 exp(-(693 - 600) /
    71.835), not Table 3.5's 6.2e-12 whatever the altitude; a given density wins."""
    import math

    out = _in_process("disturbance-budget", "--altitude-km", "693")
    rho = 1.454e-13 * math.exp(-(693 - 600) / 71.835)
    assert out["density_kg_m3"] == pytest.approx(rho, rel=1e-12)
    given = _in_process("disturbance-budget", "--altitude-km", "693", "--density-kg-m3",
                        "6.2e-12")
    assert given["density_kg_m3"] == 6.2e-12
    assert out["drag_nm"] == pytest.approx(given["drag_nm"] * rho / 6.2e-12, rel=1e-12)
