"""Bad input exits with status 2 and one line naming field, value and expectation."""

import subprocess
import sys
import tomllib

import pytest

from adcskit.scenario import ScenarioError, load_scenario, preset_names, scenario_from_dict, to_toml

BASE = tomllib.loads(to_toml(load_scenario("compass1-detumble-ideal")))


def edited(path, value=None, rename=None):
    data = tomllib.loads(to_toml(load_scenario("compass1-detumble-ideal")))
    *parents, key = path.split(".")
    table = data
    for p in parents:
        table = table[p]
    if rename:
        table[rename] = table.pop(key)
    else:
        table[key] = value
    return data


KEPLER = {"epoch_utc": "2023-12-16T12:00:00Z",
          "spacecraft": {"inertia_kg_m2": [22.97, 7.78, 23.19]},
          "orbit": {"model": "kepler", "semi_major_axis_km": 6851, "eccentricity": 1.2,
                    "inclination_deg": 97.4, "raan_deg": 0, "arg_perigee_deg": 101.58,
                    "true_anomaly_deg": 0}, "simulation": {"duration_s": 100}}
L1 = BASE["orbit"]["tle_line1"]
# a team's minimal scenario: inertia, orbit, duration (no [fsw]: the default B-dot controller)
MINIMAL = {**KEPLER, "orbit": {**KEPLER["orbit"], "eccentricity": 0.0018}}
RUNS_FSW = {"fsw": {"period_s": 0.5}}
BDOT = {"fsw": {"period_s": 0.5}, "actuators": {"magnetorquer": {"max_dipole_am2": 0.2}}}
TRACKS = {"fsw": {"controller": "detumble-track", "period_s": 0.5},
          "actuators": {"magnetorquer": {"max_dipole_am2": 0.2}}}

CASES = {
    "misspelled key": (edited("spacecraft.inertia_kg_m2", rename="inertai_kg_m2"),
                       "spacecraft.inertai_kg_m2", "unknown key"),
    "negative inertia": (edited("spacecraft.inertia_kg_m2", [-1e-3, 2e-3, 2e-3]),
                         "spacecraft.inertia_kg_m2", "positive-definite"),
    "not positive definite": (
        edited("spacecraft.inertia_kg_m2", [[1e-3, 2e-3, 0], [2e-3, 1e-3, 0], [0, 0, 1e-3]]),
        "spacecraft.inertia_kg_m2", "positive-definite"),
    "triangle inequality": (edited("spacecraft.inertia_kg_m2", [1e-3, 1e-3, 3e-3]),
                            "spacecraft.inertia_kg_m2", "triangle inequality"),
    "eccentricity >= 1": (KEPLER, "orbit.eccentricity", "less than 1"),
    "malformed TLE": (edited("orbit.tle_line1", L1[:-1] + "6"), "orbit.tle_line1", "checksum"),
    "short TLE": (edited("orbit.tle_line2", BASE["orbit"]["tle_line2"][:60]), "orbit.tle_line2",
                  "69 characters"),
    "fsw period": (edited("fsw.period_s", 0.25), "fsw.period_s", "multiple of simulation.step_s"),
    "IGRF-10 out of its years": ({**MINIMAL, "fsw": {"controller": "none"},
                                  "environment": {"igrf_model": "IGRF-10"}},
                                 "environment.igrf_model", "epoch in 2005-2009"),
    # values no published mission stands in for (issue 14)
    "no flight-software period": (MINIMAL, "fsw.period_s",
                                  "missing; fsw.controller = \"bdot\" runs every fsw.period_s; "
                                  "expected the flight-software period [s]"),
    "estimator without period": ({**MINIMAL, "fsw": {"controller": "none", "estimator": "mekf"},
                                  "sensors": {"gyro": {}}}, "fsw.period_s",
                                 "fsw.estimator = \"mekf\" runs every fsw.period_s"),
    "no coil limit": ({**MINIMAL, **RUNS_FSW}, "actuators.magnetorquer.max_dipole_am2",
                      "missing; fsw.controller = \"bdot\" commands the coils; expected the "
                      "saturation dipole of each coil [A m^2]"),
    "no coil limit for dumping": (
        {**MINIMAL, "fsw": {"controller": "sequence", "period_s": 0.5, "sequence": {"modes": [
            {"name": "nadir", "law": "pointing", "dumping": True}]},
            "pointing": {"natural_frequency_rad_s": 0.05, "damping_ratio": 0.7}},
         "actuators": {"wheels": {"layout": "orthogonal", "rotor_inertia_kg_m2": 3.2e-6,
                                  "max_speed_rpm": 6000.0, "max_torque_nm": 1e-3}}},
        "actuators.magnetorquer.max_dipole_am2", "fsw.sequence mode \"nadir\" commands the coils"),
    "no B-dot filter": ({**MINIMAL, **BDOT}, "fsw.bdot.cutoff_rad_s",
                        "missing; fsw.controller = \"bdot\" filters the field rate; expected the "
                        "state-variable filter's cutoff w_c [rad/s]"),
    "outage without its cone": (
        {**MINIMAL, "fsw": {"controller": "magnetic-lqr", "period_s": 0.5, "lqr": {
            "attitude": "ideal", "outage": True}},
         "sensors": {"sun": {"layout": "compass1", "fov_deg": 140.0}},
         "actuators": {"magnetorquer": {"max_dipole_am2": 0.2}}},
        "fsw.lqr.nadir_cone_deg", "fsw.lqr.outage = true stops commanding"),
    "no tracking gain": ({**MINIMAL, **TRACKS}, "fsw.tracking.k1",
                         "missing; fsw.controller = \"detumble-track\" tracks"),
    "no tracking filter cutoff": (
        {**MINIMAL, **TRACKS, "fsw": {**TRACKS["fsw"], "tracking": {"k1": 1e-4, "k2": 0.01}}},
        "fsw.tracking.attitude_cutoff_rad_s", "cutoff [rad/s] (Pareschi: 0.5) or filters = false"),
    "no wheel-choice threshold": (
        {**MINIMAL, **TRACKS, "fsw": {**TRACKS["fsw"], "tracking": {
            "k1": 1e-4, "k2": 0.01, "filters": False}}},
        "fsw.tracking.wheel_threshold_t", "missing; fsw.tracking.allocation = "
        "\"magnetorquers-wheels\" picks a wheel by |B_x|"),
    "no detumble exit": (
        {**MINIMAL, **TRACKS, "fsw": {**TRACKS["fsw"], "tracking": {
            "k1": 1e-4, "k2": 0.01, "filters": False, "wheel_threshold_t": 1e-5}, "detumble": {
            "derivative_cutoff_rad_s": 0.1}}},
        "fsw.detumble.exit_rate_per_s", "or exit_time_s"),
    "one-layer atmosphere": ({**MINIMAL, "fsw": {"controller": "none"},
                              "environment": {"atmosphere": "exponential"}},
                             "environment.exponential_rho0_kg_m3",
                             "missing; environment.atmosphere = \"exponential\" is one layer"),
    "sun sensors without their layout": (
        {**MINIMAL, "fsw": {"controller": "none"}, "sensors": {"sun": {"fov_deg": 120.0}}},
        "sensors.sun.layout", "missing"),
    "horizon sensor without its boresight": (
        {**MINIMAL, "fsw": {"controller": "none"}, "sensors": {"horizon": {"fov_deg": 33.0}}},
        "sensors.horizon.boresight", "missing"),
    "reflectance model without its reflectivity": (
        {**MINIMAL, "fsw": {"controller": "none"}, "environment": {
            "srp": True, "srp_model": "reflectance"},
         "spacecraft": {**MINIMAL["spacecraft"], "geometry": {"preset": "cube",
                                                              "cube_side_m": 0.1}}},
        "environment.reflectance", "missing; environment.srp_model = \"reflectance\""),
    "field map without its step": (
        {**MINIMAL, "fsw": {"controller": "none", "onboard": {"field": "map"}}},
        "fsw.onboard.map_step_deg", "missing; fsw.onboard.field = \"map\""),
    "a map's cell error without a map": (
        {**MINIMAL, "fsw": {"controller": "none", "onboard": {"map_cell_error": True}}},
        "fsw.onboard", "map_cell_error = true: the error of an on-board map; expected "
        "field = \"map\", got \"truth\""),
    "a map's fitted nodes without a map": (
        {**MINIMAL, "fsw": {"controller": "none", "onboard": {"map_nodes": "least-squares"}}},
        "fsw.onboard", "map_nodes = \"least-squares\": the nodes of an on-board map; expected "
        "field = \"map\", got \"truth\""),
    "a least-squares map that does not close in longitude": (
        {**MINIMAL, "fsw": {"controller": "none", "onboard": {
            "field": "map", "map_step_deg": 7.0, "map_nodes": "least-squares"}}},
        "fsw.onboard", "map_step_deg = 7.0: a least-squares map closes on itself in longitude; "
        "expected a step that divides 360 deg"),
    # issue 33: refused at load, not 30 s into the run
    "epoch past the field model": ({**MINIMAL, "epoch_utc": "2031-01-01T00:00:00Z",
                                    "fsw": {"controller": "none"}}, "epoch_utc",
                                   "environment.igrf_model = \"IGRF-14\" ends on 2030-01-01"),
    "quaternion and Euler angles": (
        {**MINIMAL, "fsw": {"controller": "none"},
         "initial": {"q_bn": [0.0, 0.0, 0.0, 1.0], "euler_312_deg": [0.0, 0.0, 90.0]}},
        "initial", "q_bn and euler_312_deg both given; expected one of them"),
    "cube without side": ({**MINIMAL, "fsw": {"controller": "none"},
                           "spacecraft": {**MINIMAL["spacecraft"], "geometry": {"preset": "cube"}}},
                          "spacecraft.geometry", "needs cube_side_m"),
}


@pytest.mark.parametrize("case", CASES)
def test_library_error_names_the_field(case):
    data, field, expected = CASES[case]
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(data)
    message = str(err.value)
    assert message.startswith(field) and expected in message and "\n" not in message


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "adcskit.cli", *args], capture_output=True,
                          text=True, timeout=300)


def _write(tmp_path, data):
    from adcskit.scenario.loading import _write_table

    lines = []
    _write_table(data, [], lines)
    path = tmp_path / "bad.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("case", ["misspelled key", "not positive definite", "eccentricity >= 1",
                                  "malformed TLE", "IGRF-10 out of its years",
                                  "no flight-software period", "no coil limit",
                                  "epoch past the field model"])
def test_cli_exits_2_with_one_line(tmp_path, case):
    data, field, expected = CASES[case]
    proc = _cli("run", str(_write(tmp_path, data)), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {field}") and expected in lines[0]
    assert "Traceback" not in proc.stderr + proc.stdout


def test_cli_unknown_preset():
    proc = _cli("run", "compass1-detumbel")
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "error: scenario 'compass1-detumbel': unknown preset; expected a TOML file or one of: "
        + ", ".join(preset_names())]


def test_show_round_trips_through_run_loader(tmp_path):
    proc = _cli("show", "compass1-detumble-ideal")
    assert proc.returncode == 0
    path = tmp_path / "resolved.toml"
    path.write_text(proc.stdout)
    assert load_scenario(path) == load_scenario("compass1-detumble-ideal")
    assert to_toml(load_scenario(path)) == proc.stdout.replace("  # default", "")
    assert to_toml(load_scenario("compass1-detumble-ideal"), mark_defaults=True) == proc.stdout


def test_presets_are_listed():
    proc = _cli("presets")
    assert proc.returncode == 0 and "compass1-detumble-ideal" in proc.stdout


HARDWARE_CASES = {
    "fov above 180": ({"sensors": {"sun": {"layout": "compass1", "fov_deg": 200.0}}},
                      "sensors.sun.fov_deg",
                      "less than or equal to 180"),
    "negative noise density": (
        {"sensors": {"magnetometer": {"noise_density_nt_per_sqrt_hz": -1.18}}},
        "sensors.magnetometer.noise_density_nt_per_sqrt_hz", "greater than or equal to 0"),
    "optical coefficients": (
        {"spacecraft": {"geometry": {"preset": "cube", "body": {"rho_s": 0.5, "rho_d": 0.3,
                                                                "rho_a": 0.3}}}},
        "spacecraft.geometry.body", "sum to 1"),
    "zero normal": (
        {"spacecraft": {"geometry": {"preset": "custom", "facets": [
            {"area_m2": 0.01, "normal": [0.0, 0.0, 0.0], "centre_m": [0.05, 0, 0]}]}}},
        "spacecraft.geometry.facets.0.normal", "zero vector"),
}


def merged(extra):
    data = tomllib.loads(to_toml(load_scenario("compass1-detumble-ideal")))

    def merge(a, b):
        for k, v in b.items():
            if isinstance(v, dict) and isinstance(a.get(k), dict):
                merge(a[k], v)
            else:
                a[k] = v

    merge(data, extra)
    return data


@pytest.mark.parametrize("case", HARDWARE_CASES)
def test_hardware_errors_exit_2_naming_the_field(tmp_path, case):
    extra, field, expected = HARDWARE_CASES[case]
    proc = _cli("run", str(_write(tmp_path, merged(extra))), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {field}") and expected in lines[0], \
        lines


@pytest.mark.parametrize("name", preset_names())
def test_every_preset_loads_and_round_trips(name):
    sc = load_scenario(name)
    assert sc.name == name and sc.description
    assert scenario_from_dict(tomllib.loads(to_toml(sc))) == sc


def test_cli_campaign_with_refused_draws_exits_2_with_the_error_line_alone(tmp_path):
    """Refused at the draw check after the workers started: no progress bar left behind."""
    path = tmp_path / "wild.toml"
    path.write_text('base = "compass1-detumble-ideal"\n[simulation]\nduration_s = 60.0\n'
                    '[dispersions."initial.w_bn_body_rad_s"]\n'
                    'distribution = "normal"\nsigma = 40.0\napply = "set"\n')
    proc = _cli("campaign", str(path), "--runs", "4", "--chunk", "2", "--workers", "2",
                "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: dispersions: seed 0: 100 draws")
    assert proc.stdout.strip() == ""
