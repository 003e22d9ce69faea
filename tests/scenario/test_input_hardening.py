"""Non-finite, mistyped and absurd values are refused at load (and on assignment), in one line
naming the field; resources and numerics are checked before any work starts."""

import math
import tomllib

import numpy as np
import pytest

from adcskit.scenario import ScenarioError, load_scenario, scenario_from_dict, to_toml
from adcskit.scenario.budget import MAX_ORBIT_ANGLE_PER_EPHEMERIS_STEP_RAD

MU_EARTH = 3.986004418e14  # m^3/s^2 (IERS 2010 conventions, Table 1.1)


def data(preset="compass1-detumble-ideal"):
    return tomllib.loads(to_toml(load_scenario(preset)))


def edited(path, value, preset="compass1-detumble-ideal"):
    d = data(preset)
    *parents, key = path.split(".")
    table = d
    for p in parents:
        table = table[p]
    table[key] = value
    return d


def refused(d) -> str:
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(d)
    message = str(err.value)
    assert "\n" not in message
    return message


NAN, INF = math.nan, math.inf
NON_FINITE = {
    "initial.w_bn_body_rad_s": [NAN, 0.0, 0.0],
    "initial.q_bn": [NAN, 0.0, 0.0, 1.0],
    "spacecraft.inertia_kg_m2": [1e-3, INF, 1e-3],
    "sensors.magnetometer.noise_sigma_nt": INF,
    "fsw.bdot.gain": -INF,
    "simulation.duration_s": INF,
    "fsw.period_s": INF,
    "simulation.step_s": NAN,
}


@pytest.mark.parametrize("path", NON_FINITE)
def test_non_finite_values_are_refused_by_name(path):
    message = refused(edited(path, NON_FINITE[path]))
    assert message.startswith(path) and "finite number" in message


def test_strings_are_not_numbers():
    message = refused(edited("simulation.duration_s", "300"))
    assert message.startswith("simulation.duration_s = '300'") and "valid number" in message


def test_echoed_values_are_cut():
    message = refused(edited("spacecraft.inertia_kg_m2", [[1.0] * 1000] * 3))
    assert message.startswith("spacecraft.inertia_kg_m2") and len(message) < 300


def test_control_characters_in_the_name_are_refused():
    assert refused(edited("name", "a\u0000b")).startswith("name = 'a\\x00b'")


@pytest.mark.parametrize("seed, ok", [(-1, False), (2**63 - 1, True), (2**63, False)])
def test_seed_fits_the_random_keys(seed, ok):
    d = edited("simulation.seed", seed)
    if ok:
        assert scenario_from_dict(d).simulation.seed == seed
    else:
        assert refused(d).startswith("simulation.seed")


@pytest.mark.parametrize("path, value", [("simulation.step_s", -0.1), ("fsw.bdot.gain", 5.0),
                                         ("simulation.duration_s", "300"),
                                         ("initial.w_bn_body_rad_s", [NAN, 0.0, 0.0]),
                                         ("fsw.period_s", 0.25)])
def test_assignment_is_refused_exactly_as_the_toml(path, value):
    sc = load_scenario("compass1-detumble-ideal")
    *parents, key = path.split(".")
    table = sc
    for p in parents:
        table = getattr(table, p)
    before = getattr(table, key)
    with pytest.raises(ScenarioError) as err:
        setattr(table, key, value)
    assert str(err.value) == refused(edited(path, value))
    assert getattr(table, key) == before  # the scenario is left as it was


def test_a_valid_assignment_is_kept():
    sc = load_scenario("compass1-detumble-ideal")
    sc.fsw.bdot.gain = -100.0
    assert sc.fsw.bdot.gain == -100.0


def test_files_that_are_not_scenarios(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * (2 << 20))
    binary = tmp_path / "binary.toml"
    binary.write_bytes(bytes(range(256)))
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 5000 + "]" * 5000)
    for path, expected in [(big, "larger than"), (binary, "not UTF-8"), (deep, "nested")]:
        with pytest.raises(ScenarioError, match=expected):
            load_scenario(path)


KEPLER = {"epoch_utc": "2023-12-16T12:00:00Z",
          "spacecraft": {"inertia_kg_m2": [22.97, 7.78, 23.19]},
          "orbit": {"model": "kepler", "semi_major_axis_km": 7000.0, "eccentricity": 0.0,
                    "inclination_deg": 97.4, "raan_deg": 0.0, "arg_perigee_deg": 0.0,
                    "true_anomaly_deg": 0.0},
          "simulation": {"duration_s": 1000.0, "step_s": 0.5, "log_interval_s": 10.0},
          "fsw": {"controller": "none"}}


def kepler(**simulation):
    d = tomllib.loads(to_toml(scenario_from_dict(KEPLER)))
    d["simulation"].update(simulation)
    return d


def test_ephemeris_grid_limit_is_the_orbit_angle():
    period = 2 * math.pi * math.sqrt(7000e3**3 / MU_EARTH)  # 5828.5 s
    assert scenario_from_dict(KEPLER).orbit.period_s == pytest.approx(period, rel=1e-9)
    longest = MAX_ORBIT_ANGLE_PER_EPHEMERIS_STEP_RAD * period / (2 * math.pi)  # 9.28 s
    assert scenario_from_dict(kepler(ephemeris_step_s=0.99 * longest))
    message = refused(kepler(ephemeris_step_s=1.01 * longest))
    assert message.startswith("simulation.ephemeris_step_s") and f"{longest:.3g} s" in message


@pytest.mark.parametrize("simulation, field, expected", [
    ({"duration_s": 1e9}, "simulation.duration_s", "integration steps"),
    ({"log_interval_s": 1e9}, "simulation.log_interval_s", "longer than the run"),
    ({"ephemeris_step_s": 1e-6, "duration_s": 1e5},
     "simulation: duration_s, ephemeris_step_s", "GiB"),
])
def test_resources_are_estimated_before_work(simulation, field, expected):
    message = refused(kepler(**simulation))
    assert message.startswith(field) and expected in message


def test_step_too_large_for_the_body_rate():
    d = kepler(step_s=0.1, log_interval_s=1.0)
    d["initial"]["w_bn_body_rad_s"] = [5.0, 0.0, 0.0]
    message = refused(d)
    assert message.startswith("simulation.step_s = 0.1") and "0.04 s" in message  # 0.2 / 5


def test_unstable_bdot_filter_is_refused():
    # forward Euler of the state-variable filter: pole 1 - w_c Ts, unstable for w_c Ts > 2
    message = refused(edited("fsw.bdot.cutoff_rad_s", 4.0))  # Ts = 0.5 s
    assert message.startswith("fsw.bdot.cutoff_rad_s = 4") and "unstable" in message


def dispersed(entry: dict, path="initial.w_bn_body_rad_s"):
    d = data()
    d["dispersions"] = {path: entry}
    return d


@pytest.mark.parametrize("path", ["simulation.duration_s", "simulation.step_s", "fsw.period_s",
                                  "sensors.horizon.rate_hz"])
def test_dispersions_that_change_the_run_shape_are_refused(path):
    d = dispersed({"distribution": "normal", "sigma": 0.1}, path)
    if path.startswith("sensors.horizon"):
        d["sensors"]["horizon"] = {"boresight": [1.0, 0.0, 0.0], "fov_deg": 33.0, "rate_hz": 2.0}
    assert refused(d).startswith(f"dispersions.{path}: sets the shape of the run")


def test_dispersion_of_an_integer_field_is_refused():
    d = dispersed({"distribution": "normal", "sigma": 1.0}, "environment.igrf_degree")
    assert "integer field" in refused(d)


def test_wrong_length_sigma_names_the_field():
    message = refused(dispersed({"distribution": "normal", "sigma": [0.1, 0.2]}))
    assert message.startswith("dispersions.initial.w_bn_body_rad_s.sigma = [0.1, 0.2]")


def test_truncation_that_would_loop_forever_is_refused():
    message = refused(dispersed({"distribution": "normal", "sigma": 0.1,
                                 "truncate_sigma": 1e-12}))
    assert "truncate_sigma" in message and "greater than or equal to 0.5" in message


def test_impossible_draws_give_one_line():
    from adcskit.scenario import realise

    d = dispersed({"distribution": "normal", "mean": -10.0, "sigma": 0.0, "apply": "set"},
                  "sensors.magnetometer.resolution_nt")
    with pytest.raises(ScenarioError) as err:
        realise(scenario_from_dict(d), 3)
    message = str(err.value)
    assert "\n" not in message and "seed 3" in message and "resolution_nt" in message


@pytest.mark.parametrize("seed", [-1, 2**63, "abc"])
def test_a_run_seed_outside_the_keys_names_the_field(seed):
    from adcskit.scenario import realise

    with pytest.raises(ScenarioError, match=r"^simulation\.seed = "):
        realise(load_scenario("compass1-detumble-ideal"), seed)


def _with_checksum(line: str) -> str:
    from adcskit.scenario.tle import tle_checksum

    return line[:68] + str(tle_checksum(line))


def test_tle_with_its_perigee_inside_the_earth_is_refused():
    d = data()
    l2 = d["orbit"]["tle_line2"]
    # e = 0.1 at 15 rev/day: a = (mu / n^2)^(1/3) = 6945 km (mu = 398600.8 km^3/s^2, WGS-72),
    # a (1 - e) = 6251 km, below the 6378 km equatorial radius
    d["orbit"]["tle_line2"] = _with_checksum(l2[:26] + "1000000" + l2[33:52] + "15.00000000"
                                             + l2[63:])
    message = refused(d)
    assert message.startswith("orbit.tle_line2: perigee radius") and "inside the Earth" in message


def test_tle_that_decays_during_the_run_is_refused():
    d = data()
    l1, l2 = d["orbit"]["tle_line1"], d["orbit"]["tle_line2"]
    d["orbit"]["tle_line1"] = _with_checksum(l1[:53] + " 50000-1" + l1[61:])  # B* = 0.5
    d["orbit"]["tle_line2"] = _with_checksum(l2[:52] + "16.40000000" + l2[63:])
    d["simulation"]["duration_s"] = 5 * 86400.0
    message = refused(d)
    assert message.startswith("orbit.tle_line1/2: SGP4 fails") and "decayed" in message


@pytest.mark.parametrize("preset, path, value", [
    ("cubesat-3u", "fsw.pointing.natural_frequency_rad_s", 1e300),  # Kp = 2 wn^2 I overflowed
    ("cubesat-3u-mekf", "fsw.mekf.initial_attitude_sigma_deg", 1e300),
    ("cubesat-3u-mekf", "fsw.mekf.initial_bias_sigma_deg_per_h", 1e300),
    ("cubesat-3u-mekf", "sensors.gyro.bias_instability_deg_per_h", 1e300),  # OverflowError
    ("cubesat-3u-mekf", "sensors.gyro.rrw_deg_per_h_per_sqrt_h", 1e300),
    ("cubesat-3u-mekf", "fsw.mekf.reset_samples", 2**63),  # no int64 in the loop
    ("cubesat-3u", "spacecraft.inertia_kg_m2", [1e-12, 1e-12, 1e-12]),  # least moment
    ("cubesat-3u", "spacecraft.inertia_kg_m2", [1.0, 1.0, 1e-7]),  # condition 1e7
])
def test_values_that_crashed_the_build_are_refused_by_name(preset, path, value):
    assert refused(edited(path, value, preset)).startswith(path)


def test_bounds_at_the_stated_limits_load():
    sc = scenario_from_dict(edited("fsw.mekf.reset_samples", 10**6, "cubesat-3u-mekf"))
    assert sc.fsw.mekf.reset_samples == 10**6
    assert refused(edited("fsw.mekf.reset_samples", 10**6 + 1, "cubesat-3u-mekf")).startswith(
        "fsw.mekf.reset_samples = 1000001")
    sc = scenario_from_dict(edited("fsw.pointing.natural_frequency_rad_s", 10.0, "cubesat-3u"))
    assert sc.fsw.pointing.natural_frequency_rad_s == 10.0


def test_rotor_inertia_per_wheel_builds_as_the_same_number_for_all():
    from adcskit.component import LoopClock
    from adcskit.fsw.detumble_track import DetumbleTrack

    def wheel_inertia(value):
        sc = scenario_from_dict(edited("actuators.wheels.rotor_inertia_kg_m2", value,
                                       "microsat-mission"))
        law = DetumbleTrack.from_config(sc.fsw.tracking, LoopClock.of(sc), sc)
        return np.asarray(law.wheel_inertia).tolist()

    assert wheel_inertia([6.3662e-3, 1e-3]) == [6.3662e-3, 1e-3]  # was a TypeError in build
    assert wheel_inertia(6.3662e-3) == [6.3662e-3, 6.3662e-3]
