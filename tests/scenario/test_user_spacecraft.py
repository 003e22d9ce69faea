"""A team's own spacecraft: box geometry, per-axis torquer limits, mass, required hardware
values, neutral defaults, and `adcskit show` marking what came from defaults."""

import subprocess
import sys

import numpy as np
import pytest

from adcskit.scenario import ScenarioError, scenario_from_dict

CUBE3U = {
    "name": "cube3u", "epoch_utc": "2024-06-01T00:00:00Z",
    "spacecraft": {"inertia_kg_m2": [0.033, 0.033, 0.0067], "mass_kg": 4.0,
                   "geometry": {"preset": "box", "box_sides_m": [0.1, 0.1, 0.34]}},
    "orbit": {"model": "kepler", "semi_major_axis_km": 6898.137, "eccentricity": 0.0,
              "inclination_deg": 97.5, "raan_deg": 0.0, "arg_perigee_deg": 0.0,
              "true_anomaly_deg": 0.0},
    "environment": {"drag": True},
    "initial": {"w_bn_body_rad_s": [0.1, -0.1, 0.1]},
    "simulation": {"duration_s": 20.0},
    "actuators": {"magnetorquer": {"max_dipole_am2": [0.2, 0.2, 0.1]}},
}


def _with(**tables):
    import copy

    data = copy.deepcopy(CUBE3U)
    for path, value in tables.items():
        *parents, key = path.split("__")
        t = data
        for p in parents:
            t = t.setdefault(p, {})
        t[key] = value
    return data


def test_box_facets_cover_the_box_and_reduce_to_the_cube():
    from adcskit.disturbances.facets import facets_from_config

    def build_facets(sc):
        return facets_from_config(sc.spacecraft)

    box = build_facets(scenario_from_dict(CUBE3U))
    a, b, c = 0.1, 0.1, 0.34
    assert float(np.sum(box.area_m2)) == pytest.approx(2 * (a * b + b * c + c * a), rel=1e-14)
    cube = build_facets(scenario_from_dict(_with(spacecraft__geometry={
        "preset": "cube", "cube_side_m": 0.2})))
    same = build_facets(scenario_from_dict(_with(spacecraft__geometry={
        "preset": "box", "box_sides_m": [0.2, 0.2, 0.2]})))
    import jax

    for x, y in zip(jax.tree_util.tree_leaves(cube), jax.tree_util.tree_leaves(same),
                    strict=True):
        assert np.array_equal(np.asarray(x), np.asarray(y))


def test_per_axis_dipole_limits_reach_the_torquers():
    from adcskit.build import build_model

    model = build_model(scenario_from_dict(CUBE3U))
    assert np.asarray(model.actuators[0].max_dipole_am2).tolist() == [0.2, 0.2, 0.1]
    scalar = build_model(scenario_from_dict(_with(actuators__magnetorquer={
        "max_dipole_am2": 0.2})))
    assert np.asarray(scalar.actuators[0].max_dipole_am2).tolist() == [0.2, 0.2, 0.2]


@pytest.mark.parametrize("data, start, expected", [
    (_with(spacecraft__geometry={"preset": "box"}), "spacecraft.geometry",
     "three positive side lengths"),
    (_with(actuators__magnetorquer={"max_dipole_am2": [0.2, -0.2, 0.1]}),
     "actuators.magnetorquer.max_dipole_am2", "expected one positive value or three"),
    (_with(actuators__wheels={"axes": [[1.0, 0.0, 0.0]], "max_speed_rpm": 6000.0,
                              "max_torque_nm": 0.002}),
     "actuators.wheels.rotor_inertia_kg_m2", "missing"),
    (_with(sensors__magnetometer={"periodic_amplitude_nt": [30.0, 30.0, 30.0]}),
     "sensors.magnetometer", "needs periodic_period_s"),
    (_with(spacecraft__mass_kg=-4.0), "spacecraft.mass_kg", "greater than 0"),
])
def test_bad_hardware_names_the_field(data, start, expected):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(data)
    assert str(err.value).startswith(start) and expected in str(err.value), str(err.value)


def test_no_mission_values_are_inherited():
    sc = scenario_from_dict(CUBE3U)
    assert sc.fsw.bdot.gain is None and sc.fsw.lqr.gains is None
    assert sc.actuators.magnetorquer.turns_area_m2 is None
    assert sc.sensors.magnetometer.periodic_period_s is None


def test_unknown_coil_area_reports_no_charge():
    from adcskit.results.metrics import summary
    from adcskit.simulate import run

    sc = scenario_from_dict(CUBE3U)
    ds = run(sc)
    assert "charge_c" not in ds and "charge_consumed_c" not in summary(ds, sc)
    assert np.all(np.isfinite(ds["m_act"].values))
    assert np.all(np.abs(ds["m_act"].values) <= np.array([0.2, 0.2, 0.1]) * (1 + 1e-12))


def test_show_marks_defaults_and_computed_gains(tmp_path):
    from adcskit.scenario import load_scenario
    from adcskit.scenario.loading import _write_table

    lines = []
    _write_table(CUBE3U, [], lines)  # only the values the team gives
    path = tmp_path / "cube3u.toml"
    path.write_text("\n".join(lines) + "\n")
    proc = subprocess.run([sys.executable, "-m", "adcskit.cli", "show", str(path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert "mass_kg = 4.0" in lines and "step_s = 0.1  # default" in lines
    assert "max_dipole_am2 = [0.2, 0.2, 0.1]" in lines
    assert lines[-1].startswith("# computed for this spacecraft (not given): fsw.bdot.gain = -")
    shown = tmp_path / "shown.toml"
    shown.write_text(proc.stdout)
    assert load_scenario(shown) == load_scenario(path)
