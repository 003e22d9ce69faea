"""adcskit.scenario.keys: a dotted key names one value of a scenario's nested tables; checked
against the scenario's own attributes (pydantic's model, a second reading of the same TOML)."""

import pytest

from adcskit.scenario import get_key, load_scenario, scenario_from_dict, set_key


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("cubesat-3u")


def test_a_key_reads_the_value_the_scenario_holds(scenario):
    data = scenario.model_dump(mode="json")
    assert get_key(data, "fsw.pointing.natural_frequency_rad_s") \
        == scenario.fsw.pointing.natural_frequency_rad_s == 0.05  # cubesat-3u.toml
    assert get_key(data, "spacecraft.inertia_kg_m2") == scenario.spacecraft.inertia_kg_m2
    assert get_key(data, "fsw.pointing.kp_nm") is None  # left out: None in the dump
    assert get_key(data, "fsw") is data["fsw"]  # a table is a value too


@pytest.mark.parametrize("key", ["fsw.pointing.nope",  # its last name absent
                                 "nope.natural_frequency_rad_s",  # a table absent
                                 "fsw.lqr.gains.k",  # through a table left out (None)
                                 "spacecraft.inertia_kg_m2.0",  # into a list: no indices
                                 "fsw.pointing.damping_ratio.x"])  # through a number
def test_a_key_that_names_nothing(scenario, key):
    data = scenario.model_dump(mode="json")
    with pytest.raises(KeyError) as caught:
        get_key(data, key)
    assert caught.value.args == (key,)
    absent = object()
    assert get_key(data, key, absent) is absent and get_key(data, key, None) is None
    if key != "fsw.pointing.nope":  # a last name may be new; the tables on its way may not
        with pytest.raises(KeyError) as caught:
            set_key(data, key, 1.0)
        assert caught.value.args == (key,)
        assert data == scenario.model_dump(mode="json")  # and nothing was made


def test_a_key_sets_the_value_the_scenario_then_loads(scenario):
    data = scenario.model_dump(mode="json", exclude_none=True)
    set_key(data, "fsw.pointing.natural_frequency_rad_s", 0.08)
    set_key(data, "spacecraft.residual_dipole_am2", [0.001, 0.0, -0.002])
    set_key(data, "fsw.pointing.null_space_speed_rpm", 500.0)  # left out: a new last name
    set_key(data, "epoch_utc", "2024-03-20T00:00:00Z")  # a top-level key
    changed = scenario_from_dict(data)
    assert changed.fsw.pointing.natural_frequency_rad_s == 0.08
    assert changed.spacecraft.residual_dipole_am2 == [0.001, 0.0, -0.002]
    assert changed.fsw.pointing.null_space_speed_rpm == 500.0
    assert get_key(changed.model_dump(mode="json"), "epoch_utc").startswith("2024-03-20T00:00:00")
    assert changed.fsw.pointing.damping_ratio == scenario.fsw.pointing.damping_ratio  # untouched
