"""The controller contract: a team's own law, written in its own package (a module made in a
temporary folder, outside adcskit), registered with one line, named by a scenario with its own
``[fsw.<name>]`` table, validated like every built-in table, and flown.

The law is a B-dot by backward difference, m = C (B(k) - B(k-1)) / Ts: the built-in B-dot's
state-variable filter at w_c Ts = 1 is that difference (``adcskit.fsw.bdot``), its state
Bhat(k+1) = Bhat(k) + (B(k) - Bhat(k)) equal to B(k) up to one rounding, so the two
implementations give the same run to round-off: the dipole within a few ulps (2e-16 relative
is one), the attitude and rate within 1e-12."""

import importlib
import sys
import textwrap

import numpy as np
import pytest

import adcskit
from adcskit import components
from adcskit.components import CONTROLLERS, computed_gains
from adcskit.scenario import ScenarioError, load_scenario, scenario_from_dict, to_toml
from adcskit.scenario.laws import CONTROLLERS as CONTROLLER_RULES

TEAM_PACKAGE = '''
"""A team's flight software: B-dot by backward difference."""

import jax.numpy as jnp
from pydantic import Field

from adcskit._pytree import pytree_dataclass, static
from adcskit.component import Signal
from adcskit.controller import Law
from adcskit.scenario.common import Strict
from adcskit.scenario.laws import LawRules, Required


class DifferenceBdotTable(Strict):
    """[fsw.difference_bdot]: the team's keys."""

    gain_am2_s_per_t: float | None = Field(None, lt=0)
    engage_after_samples: int = Field(0, ge=0)


GAIN = Required("fsw.difference_bdot.gain_am2_s_per_t", "the B-dot gain [A m^2 s/T], negative")


@pytree_dataclass
class DifferenceBdot(Law):
    gain: float
    sample_time_s: float
    engage_after_samples: int = static(0)
    rules = LawRules(
        "difference_bdot",
        requires=((GAIN, lambda sc: "fsw.controller = \\"difference_bdot\\" scales the rate"),),
        coils=lambda sc: "fsw.controller = \\"difference_bdot\\" commands the coils",
        detumbles=lambda sc: True)
    ephemeris_needs = ()
    signals = (Signal("b_rate_estimate", "T/s", "backward difference of the field", ("axis",)),)

    @classmethod
    def from_config(cls, table, clock, scenario):
        return cls(table.gain_am2_s_per_t, clock.fsw_period_s, table.engage_after_samples)

    def init(self):
        return {"b_prev": jnp.zeros(3), "samples": jnp.zeros((), jnp.int64),
                "b_rate": jnp.zeros(3)}

    def step(self, state, readings, refs):
        b = readings["b_meas"]
        b_rate = (b - state["b_prev"]) / self.sample_time_s
        m = jnp.where(state["samples"] >= self.engage_after_samples, self.gain * b_rate, 0.0)
        return {"b_prev": b, "samples": state["samples"] + 1, "b_rate": b_rate}, {"m_req": m}

    def estimates(self, state):
        return {"b_rate_estimate": state["b_rate"]}
'''


@pytest.fixture
def team_law(tmp_path):
    """The team's package on the path, its law registered; both undone afterwards."""
    (tmp_path / "team_fsw.py").write_text(textwrap.dedent(TEAM_PACKAGE))
    sys.path.insert(0, str(tmp_path))
    module = importlib.import_module("team_fsw")
    adcskit.register("controller", "fsw.difference_bdot", module.DifferenceBdot,
                     table=module.DifferenceBdotTable)
    yield module
    components.unregister("fsw.difference_bdot")
    sys.path.remove(str(tmp_path))
    sys.modules.pop("team_fsw", None)


def _ideal_detumble(**fsw):
    data = load_scenario("compass1-detumble-ideal").model_dump(mode="json", exclude_none=True)
    data["simulation"].pop("duration_orbits", None)
    data["simulation"]["duration_s"] = 300.0
    data["fsw"].update(fsw)
    return data


def test_a_team_law_flies_and_equals_the_built_in_bdot_to_round_off(team_law):
    builtin = scenario_from_dict(_ideal_detumble())
    assert builtin.fsw.bdot.cutoff_rad_s * builtin.fsw.period_s == 1.0  # w_c Ts = 1
    gain = builtin.fsw.bdot.gain or computed_gains(builtin)["fsw.bdot.gain"]
    team = scenario_from_dict(_ideal_detumble(
        controller="difference_bdot", difference_bdot={"gain_am2_s_per_t": gain}))
    a, b = adcskit.run(builtin), adcskit.run(team)
    assert np.any(a["m_cmd"].values != 0)
    np.testing.assert_allclose(b["m_cmd"].values, a["m_cmd"].values, rtol=1e-15, atol=1e-17)
    for name in ("q_bn", "w_bn_body"):
        np.testing.assert_allclose(b[name].values, a[name].values, rtol=1e-12, atol=1e-15)
    # the team's own signal is logged with its unit
    assert b["b_rate_estimate"].attrs["units"] == "T/s"
    assert "[fsw.difference_bdot]" in to_toml(team)


def test_a_team_table_refuses_a_bad_key_and_a_bad_value_in_one_line(team_law):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(_ideal_detumble(controller="difference_bdot",
                                           difference_bdot={"gain": -1.0}))
    assert str(err.value) == ("fsw.difference_bdot.gain: unknown key; expected one of: "
                              "gain_am2_s_per_t, engage_after_samples")
    with pytest.raises(ScenarioError, match=r"^fsw\.difference_bdot\.gain_am2_s_per_t = 1\.0: "
                       r"Input should be less than 0$"):
        scenario_from_dict(_ideal_detumble(controller="difference_bdot",
                                           difference_bdot={"gain_am2_s_per_t": 1.0}))


def test_a_team_law_states_what_it_requires(team_law):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(_ideal_detumble(controller="difference_bdot"))
    assert str(err.value) == (
        "fsw.difference_bdot.gain_am2_s_per_t: missing; fsw.controller = \"difference_bdot\" "
        "scales the rate; expected the B-dot gain [A m^2 s/T], negative")


def test_an_unregistered_law_is_an_unknown_controller():
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(_ideal_detumble(controller="difference_bdot"))
    assert str(err.value).startswith(
        "fsw.controller = 'difference_bdot': expected one of 'bdot', 'none', ")


def test_a_law_that_is_not_a_law_or_clashes_is_refused(team_law):
    with pytest.raises(TypeError, match="expected a subclass of adcskit.controller.Law"):
        adcskit.register("controller", "fsw.other", object)
    with pytest.raises(ValueError, match="already a controller"):
        adcskit.register("controller", "fsw.bdot", team_law.DifferenceBdot)


def test_every_built_in_law_is_registered_with_its_rules():
    """The runtime registry and the scenario's rules name the same laws, each class carrying
    the rules under its own name."""
    assert set(CONTROLLERS) == set(CONTROLLER_RULES)
    for name, cls in CONTROLLERS.items():
        assert cls.rules is CONTROLLER_RULES[name]
