"""Non-finite, mistyped and absurd values are refused at load (and on assignment), in one line
naming the field; resources and numerics are checked before any work starts."""

import math
import tomllib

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
    ({"duration_s": 1e12}, "simulation.duration_s", "integration steps"),
    ({"log_interval_s": 1e9}, "simulation.log_interval_s", "longer than the run"),
    ({"ephemeris_step_s": 1e-6, "duration_s": 1e5},
     "simulation: duration_s, ephemeris_step_s", "GiB"),
])
def test_resources_are_estimated_before_work(simulation, field, expected):
    message = refused(kepler(**simulation))
    assert message.startswith(field) and expected in message


def test_step_too_large_for_the_body_rate():
    d = kepler(step_s=0.1, log_interval_s=1.0)
    d["initial"]["w_bn_body_rad_s"] = [200.0, 0.0, 0.0]
    message = refused(d)
    assert message.startswith("simulation.step_s = 0.1") and "0.001 s" in message  # 0.2 / 200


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


def _loads_without_blocking(source, fifo):
    """``load_scenario(source)``'s ScenarioError message; fails (after releasing the reader
    with a writer) if reading blocks on ``fifo``."""
    import os
    import threading

    outcome = {}

    def load():
        try:
            load_scenario(source)
        except ScenarioError as exc:
            outcome["message"] = str(exc)

    reader = threading.Thread(target=load, daemon=True)
    reader.start()
    reader.join(5.0)
    if reader.is_alive():  # blocked in open(): a writer lets it go on
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        reader.join(5.0)
        pytest.fail(f"reading {source} waited for a writer of {fifo}")
    return outcome.get("message", "")


def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path):
    import os

    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    assert _loads_without_blocking(fifo, fifo) == (
        f"scenario file {str(fifo)!r}: a FIFO, not a regular file; expected a TOML scenario "
        "of a few kB")
    (tmp_path / "child.toml").write_text('base = "fifo.toml"\n')
    assert _loads_without_blocking(tmp_path / "child.toml", fifo).startswith(
        "base = 'fifo.toml': ") and "a FIFO, not a regular file" in \
        _loads_without_blocking(tmp_path / "child.toml", fifo)


@pytest.mark.parametrize("name, kind", [("folder.toml", "a folder"),
                                        ("/dev/null", "a character device")])
def test_folders_and_devices_are_refused_as_scenarios(tmp_path, name, kind):
    path = tmp_path / name
    if name == "folder.toml":
        path.mkdir()
    with pytest.raises(ScenarioError, match=f"{kind}, not a regular file"):
        load_scenario(path)


def _refused_in_time(text: str, tmp_path, seconds: float = 1.0) -> str:
    import time

    path = tmp_path / "big.toml"
    path.write_text(text)
    t0 = time.perf_counter()
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert time.perf_counter() - t0 < seconds
    assert "\n" not in str(err.value)
    return str(err.value)


@pytest.mark.parametrize("text", [
    "a" + ".a" * 99_999 + " = 1\n",  # 200 kB: minutes in tomllib (its cost is quadratic)
    "[a" + ".a" * 99_999 + "]\n",
    "x = { " + '"a" . ' * 20_000 + "a = 1 }\n",
])
def test_a_key_of_many_parts_is_refused_before_parsing(text, tmp_path):
    from adcskit.scenario.loading import MAX_KEY_PARTS

    message = _refused_in_time(text, tmp_path)
    assert "line 1: key " in message and message.endswith(
        f"parts; expected at most {MAX_KEY_PARTS}")


def test_dots_in_strings_comments_and_numbers_are_no_key_parts(tmp_path):
    from adcskit.scenario.loading import MAX_KEY_PARTS

    dotted = ".".join(["a"] * (MAX_KEY_PARTS + 1))
    path = tmp_path / "dots.toml"
    path.write_text(f'base = "compass1-detumble-ideal"  # {dotted}\nname = "{dotted}"\n'
                    f"description = '''\n{dotted}\n'''\n[initial]\n"
                    "w_bn_body_rad_s = [0.01, 0.0125, 0.015]\n")
    sc = load_scenario(path)
    assert sc.name == dotted and sc.initial.w_bn_body_rad_s == [0.01, 0.0125, 0.015]


@pytest.mark.parametrize("text, what", [
    ("a = [" + "1," * 145_000 + "]\n", "an array of more than"),
    ("a = {" + ", ".join(f"k{i} = 1" for i in range(20_000)) + "}\n",
     "an inline table of more than"),
])
def test_an_array_of_many_items_is_refused_before_parsing(text, what, tmp_path):
    from adcskit.scenario.loading import MAX_ARRAY_ITEMS

    message = _refused_in_time(text, tmp_path)
    assert f"line 1: {what} {MAX_ARRAY_ITEMS} items; expected at most" in message


def test_the_error_of_a_long_array_is_found_in_linear_time():
    import time

    long = edited("spacecraft.inertia_kg_m2", [1.0] * 20_000)  # 20,001 errors: 40 s when
    t0 = time.perf_counter()  # each was compared with all the others
    message = refused(long)
    assert time.perf_counter() - t0 < 3.0
    assert message.startswith("spacecraft.inertia_kg_m2 = [1.0, 1.0") and \
        message.endswith("at most 3 items after validation, not 20000")


def _chain(tmp_path, files: int):
    """``files`` scenario files, each the base of the one before, the last on a preset."""
    for k in range(files):
        base = f"f{k + 1}.toml" if k + 1 < files else "compass1-detumble-ideal"
        (tmp_path / f"f{k}.toml").write_text(f'base = "{base}"\n')
    return tmp_path / "f0.toml"


def test_a_chain_of_bases_is_bounded(tmp_path):
    from adcskit.scenario.loading import MAX_BASE_CHAIN

    assert load_scenario(_chain(tmp_path, MAX_BASE_CHAIN)).name == "compass1-detumble-ideal"
    for files in (MAX_BASE_CHAIN + 2, 3000):  # 3000: a RecursionError before
        with pytest.raises(ScenarioError) as err:
            load_scenario(_chain(tmp_path, files))
        named_by = (tmp_path / f"f{MAX_BASE_CHAIN}.toml").resolve()
        assert str(err.value) == (
            f"base = 'f{MAX_BASE_CHAIN + 1}.toml': a chain of more than {MAX_BASE_CHAIN} bases;"
            f" expected at most {MAX_BASE_CHAIN} (named in {named_by})")
