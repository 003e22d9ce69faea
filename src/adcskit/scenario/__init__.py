"""Scenarios: schema, presets, loading from TOML, and one-line errors."""

from adcskit.scenario.keys import get_key, set_key
from adcskit.scenario.loading import (
    ScenarioError,
    load_scenario,
    preset_names,
    realise,
    scenario_from_dict,
    to_toml,
)
from adcskit.scenario.schema import Scenario

__all__ = ["Scenario", "ScenarioError", "get_key", "load_scenario", "preset_names", "realise",
           "scenario_from_dict", "set_key", "to_toml"]
