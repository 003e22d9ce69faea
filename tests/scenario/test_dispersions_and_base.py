"""Presets built on a base preset, dispersions drawn per run, and the generated reference."""

from pathlib import Path

import numpy as np
import pytest

from adcskit.scenario import ScenarioError, load_scenario, realise, scenario_from_dict, to_toml
from adcskit.scenario.reference import reference
from adcskit.scenario.tle import parse_tle

BASE = {"base": "compass1-detumble-ideal"}


def test_base_preset_is_overlaid_key_by_key():
    sc = scenario_from_dict({**BASE, "name": "x", "spacecraft": {"cg_m": [0.0, 0.001, 0.0]},
                             "simulation": {"duration_s": 60.0}})
    parent = load_scenario("compass1-detumble-ideal")
    assert sc.spacecraft.cg_m == [0.0, 0.001, 0.0]
    assert sc.spacecraft.inertia_kg_m2 == parent.spacecraft.inertia_kg_m2
    # duration_s replaces the base's duration_orbits instead of clashing with it
    assert sc.simulation.duration_s == 60.0 and sc.simulation.duration_orbits is None
    assert load_scenario("compass1-lqr-outage").fsw.period_s == 1.0  # three levels down


def test_bad_base_is_a_one_line_error():
    with pytest.raises(ScenarioError, match="base = 'nope': unknown preset"):
        scenario_from_dict({"base": "nope"})


def test_base_may_name_a_file_relative_to_the_file_naming_it(tmp_path):
    (tmp_path / "team").mkdir()
    (tmp_path / "team" / "cube3u.toml").write_text(
        'base = "compass1-detumble-ideal"\nname = "cube3u"\n[spacecraft]\nmass_kg = 4.0\n')
    (tmp_path / "team" / "run.toml").write_text(
        'base = "cube3u.toml"\n[simulation]\nduration_s = 60.0\n')
    sc = load_scenario(tmp_path / "team" / "run.toml")
    parent = load_scenario("compass1-detumble-ideal")
    assert sc.name == "cube3u" and sc.spacecraft.mass_kg == 4.0
    assert sc.simulation.duration_s == 60.0 and sc.orbit == parent.orbit


def test_missing_and_cyclic_base_files_are_one_line_errors(tmp_path):
    (tmp_path / "a.toml").write_text('base = "b.toml"\n')
    (tmp_path / "b.toml").write_text('base = "a.toml"\n')
    with pytest.raises(ScenarioError) as err:
        load_scenario(tmp_path / "a.toml")
    message = str(err.value)
    assert message.startswith("base = 'b.toml': scenarios name each other in a cycle")
    assert "\n" not in message
    (tmp_path / "c.toml").write_text('base = "missing.toml"\n')
    with pytest.raises(ScenarioError, match="base = 'missing.toml': No such file"):
        load_scenario(tmp_path / "c.toml")


def dispersed(**dispersions):
    return scenario_from_dict({**BASE, "dispersions": dispersions})


def test_same_seed_same_draw_and_seeds_differ():
    sc = dispersed(**{"initial.w_bn_body_rad_s": {"distribution": "uniform", "low": -0.06,
                                                  "high": 0.06, "apply": "set"}})
    a, b, c = realise(sc, 3), realise(sc, 3), realise(sc, 4)
    assert a.initial.w_bn_body_rad_s == b.initial.w_bn_body_rad_s != c.initial.w_bn_body_rad_s
    assert a.simulation.seed == 3 and a.dispersions == {}
    draws = np.array([realise(sc, s).initial.w_bn_body_rad_s for s in range(400)])
    assert draws.min() >= -0.06 and draws.max() <= 0.06
    assert abs(draws.mean()) < 0.006 and draws.std() == pytest.approx(0.12 / np.sqrt(12), rel=0.1)


def test_truncated_normal_per_axis_and_uniform_attitude():
    sc = dispersed(**{"spacecraft.cg_m": {"distribution": "normal", "sigma": [1e-3, 2e-3, 0.0],
                                          "truncate_sigma": 2.0},
                      "initial.q_bn": {"distribution": "uniform-attitude"}})
    cg = np.array([realise(sc, s).spacecraft.cg_m for s in range(300)])
    assert np.abs(cg[:, 0]).max() <= 2e-3 and np.abs(cg[:, 1]).max() <= 4e-3
    assert np.all(cg[:, 2] == 0.0)
    from scipy.stats import truncnorm

    assert cg[:, 1].std() == pytest.approx(2e-3 * truncnorm.std(-2, 2), rel=0.15)  # 0.880 sigma
    q = np.array([realise(sc, s).initial.q_bn for s in range(300)])
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    assert np.abs(q.mean(0)).max() < 0.1  # no preferred attitude


def test_inertia_stays_physical_and_raan_rewrites_the_tle():
    sc = scenario_from_dict({"base": "compass1-lqr-disturbed", "dispersions": {
        "spacecraft.inertia_kg_m2": {"distribution": "normal", "sigma": 0.3, "apply": "scale"},
        "orbit.raan_deg": {"distribution": "uniform", "low": 10.0, "high": 20.0}}})
    for s in range(50):
        drawn = realise(sc, s)
        I = np.diag(drawn.spacecraft.inertia_kg_m2) if np.ndim(
            drawn.spacecraft.inertia_kg_m2) == 1 else np.asarray(drawn.spacecraft.inertia_kg_m2)
        ev = np.linalg.eigvalsh(I)
        assert ev[0] > 0 and ev[0] + ev[1] >= ev[2] * (1 - 1e-12)
        sat = parse_tle(drawn.orbit.tle_line1, drawn.orbit.tle_line2)  # checksum valid
        assert 149.4794 <= np.degrees(sat.nodeo) <= 159.4794


def test_bad_dispersion_names_the_field():
    with pytest.raises(ScenarioError, match="dispersions.initial.nope: no such numeric field"):
        dispersed(**{"initial.nope": {"distribution": "normal", "sigma": 1.0}})
    with pytest.raises(ScenarioError, match="sigma = -1.0"):
        dispersed(**{"spacecraft.cg_m": {"distribution": "normal", "sigma": -1.0}})


def test_dispersions_round_trip_through_show():
    sc = load_scenario("microsat-mission")
    assert scenario_from_dict(__import__("tomllib").loads(to_toml(sc))) == sc


def test_docs_scenario_reference_is_current():
    path = Path(__file__).parents[2] / "docs" / "scenario.md"
    assert path.read_text() == reference(), "run: python -m adcskit.scenario.reference > " \
        "docs/scenario.md"


def test_every_key_has_a_meaning():
    """docs/scenario.md gives each key of every table a description (its last column)."""
    rows = [line for line in reference().splitlines() if line.startswith("| `")]
    assert len(rows) > 150
    empty = [row.split("|")[1].strip() for row in rows if row.rstrip().endswith("|  |")]
    assert empty == []


def test_a_draw_and_its_retries_leave_the_scenario_data_alone():
    """``draw_scenario`` copies only the tables on the way to the drawn fields: a rejected
    draw cannot leak into the next one, and the caller's dict stays as it was."""
    import copy

    from adcskit.scenario.dispersions import draw_scenario

    sc = dispersed(**{"initial.w_bn_body_rad_s": {"distribution": "uniform", "low": -0.06,
                                                  "high": 0.06, "apply": "set"},
                      "spacecraft.inertia_kg_m2": {"distribution": "normal", "sigma": 0.05,
                                                   "apply": "scale"}})
    data = sc.model_dump(mode="json", exclude_none=True)
    data["dispersions"] = {}
    before = copy.deepcopy(data)
    seen = []

    def validate(drawn):  # rejects the first three draws, as an invalid scenario would be
        seen.append(copy.deepcopy(drawn))
        if len(seen) <= 3:
            raise ValueError("rejected")
        return drawn

    drawn = draw_scenario(data, sc.dispersions, 7, validate)
    assert data == before
    assert len({str(s["initial"]["w_bn_body_rad_s"]) for s in seen}) == 4  # four draws
    for s in seen:  # each draw differs from the data at its fields only
        assert s["spacecraft"]["inertia_kg_m2"] != before["spacecraft"]["inertia_kg_m2"]
        assert s["simulation"]["seed"] == 7
        assert {k: v for k, v in s.items() if k not in ("initial", "spacecraft", "simulation")} \
            == {k: v for k, v in before.items() if k not in ("initial", "spacecraft", "simulation")}
    assert drawn == seen[-1]
