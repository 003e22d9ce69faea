"""The documentation's scenarios are valid scenarios."""

import re
import tomllib
from pathlib import Path

import pytest

from adcskit.scenario import realise, scenario_from_dict

DOCS = Path(__file__).parents[1] / "docs"
BLOCKS = re.findall(r"```toml\n(.*?)```", (DOCS / "tutorial.md").read_text(), re.S)


@pytest.mark.parametrize("text", BLOCKS, ids=[f"block{k + 1}" for k in range(len(BLOCKS))])
def test_tutorial_scenario_loads(text):
    sc = realise(scenario_from_dict(tomllib.loads(text)), 1)
    assert sc.spacecraft.inertia_kg_m2 is not None


def test_tutorial_has_its_five_steps():
    assert len(BLOCKS) == 5


def test_tutorial_step_3_is_the_ideal_detumble_preset():
    from adcskit import run
    from adcskit.results.metrics import summary
    from adcskit.validation import summary_of

    sc = scenario_from_dict(tomllib.loads(BLOCKS[2]))
    mine = summary(run(sc), realise(sc))["detumble_time_s"]
    assert mine == summary_of("compass1-detumble-ideal")["detumble_time_s"]


def test_controller_guide_runs_and_matches_the_built_in_lqr():
    """docs/controller.md: the user-written LQR equals the preset's built-in magnetic LQR
    (a second implementation of the same law) over the preset's three orbits."""
    import numpy as np

    blocks = re.findall(r"```python\n(.*?)```", (DOCS / "controller.md").read_text(), re.S)
    assert len(blocks) == 1
    namespace: dict = {}
    exec(compile(blocks[0], "docs/controller.md", "exec"), namespace)
    mine, builtin = namespace["mine"], namespace["builtin"]
    np.testing.assert_allclose(mine["q_bn"].values, builtin["q_bn"].values, rtol=0, atol=1e-9)
    np.testing.assert_allclose(mine["m_cmd"].values, builtin["m_cmd"].values, rtol=0, atol=1e-12)
