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


def test_controller_guide_lists_every_reading_the_loop_gives():
    """docs/controller.md's table of readings against what a controller is handed in a
    scenario with every sensor and an estimator feeding it (cubesat-3u with a horizon)."""
    import jax
    import jax.numpy as jnp

    from adcskit.build import build_model, initial_state
    from adcskit.scenario.loading import _preset_text

    seen = []

    class Recorder:
        def init(self):
            return {}

        def step(self, state, readings, refs):
            seen.extend(readings)
            return state, {}

    data = tomllib.loads(_preset_text("cubesat-3u"))
    data["sensors"]["horizon"] = {"boresight": [0.0, 0.0, 1.0], "fov_deg": 33.0,
                                  "accuracy_deg": 1.0}
    sc = scenario_from_dict(data)
    model = build_model(sc, controller=Recorder())
    s = initial_state(model, sc, jax.random.PRNGKey(0))
    refs = {k: jnp.ones(3) for k in ("r_eci", "v_eci", "sun_eci", "b_eci")}
    jax.eval_shape(lambda: model.controller.step(s.fsw, model.readings(s),
                                                 {**refs, "eclipse": jnp.array(False)}))
    text = (DOCS / "controller.md").read_text().split("## Readings", 1)[1]
    documented = re.findall(r"^\| `(\w+)` \|", text, re.M)
    assert sorted(documented) == sorted(set(seen))
    assert {"b_meas", "nadir_valid", "st_valid", "wheel_speed_meas", "knowledge"} <= set(seen)
