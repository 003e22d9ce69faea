"""Scenarios: schema, presets, loading from TOML, and one-line errors."""

from adcskit.scenario.loading import (
    ScenarioError,
    load_scenario,
    preset_names,
    realise,
    scenario_from_dict,
    to_toml,
)
from adcskit.scenario.schema import Scenario

__all__ = ["Scenario", "ScenarioError", "load_scenario", "preset_names", "realise",
           "scenario_from_dict", "to_toml"]
