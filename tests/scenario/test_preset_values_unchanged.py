"""Every built-in preset realises the same values as before the mission defaults were removed.

``data/preset_values_0.1.0.json`` is each preset's fully resolved scenario as the code of
commit e4807a7 produced it (``load_scenario(name).model_dump(mode="json")``). Defaults that
were Compass-1 or microsat values are now written into the presets; this test proves that no
preset's value moved. Three old defaults are left out where the preset never reads them.
"""

import json
from pathlib import Path

import pytest

from adcskit.scenario import load_scenario, preset_names

CAPTURED = json.loads((Path(__file__).parent / "data" / "preset_values_0.1.0.json").read_text())


def _leaves(d, path=""):
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _leaves(v, f"{path}.{k}" if path else k)
    else:
        yield path, d


def _unread(path: str, now: dict) -> bool:
    """Old defaults the preset's simulation never reads (so their removal changes nothing)."""
    controller = now["fsw.controller"]
    return ((path == "fsw.bdot.gain" and controller != "bdot")
            or (path == "fsw.lqr.gains" and controller != "magnetic-lqr")
            or (path == "sensors.magnetometer.periodic_period_s"
                and not any(now["sensors.magnetometer.periodic_amplitude_nt"])))


def test_every_preset_was_captured():
    assert sorted(CAPTURED) == preset_names()


@pytest.mark.parametrize("name", preset_names())
def test_preset_values_are_unchanged(name):
    now = dict(_leaves(load_scenario(name).model_dump(mode="json")))
    moved = {path: (old, now.get(path, "<absent>")) for path, old in _leaves(CAPTURED[name])
             if now.get(path, "<absent>") != old and not _unread(path, now)}
    assert moved == {}
    added = set(now) - set(dict(_leaves(CAPTURED[name])))
    assert all(now[path] is None for path in added), added  # new keys are neutral
