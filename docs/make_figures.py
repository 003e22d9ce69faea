"""Regenerate the figures of docs/validation.md from the presets' runs.

    .venv/bin/python docs/make_figures.py
"""

from pathlib import Path

from adcskit.design.knowledge import knowledge_budget
from adcskit.report.plots import (
    plot_actuators,
    plot_attitude,
    plot_knowledge,
    plot_rate_and_dipole,
)
from adcskit.scenario import load_scenario
from adcskit.validation import run_preset, summary_of

OUT = Path(__file__).parent / "img"


def main():
    OUT.mkdir(exist_ok=True)
    for name in ("compass1-detumble-ideal", "compass1-detumble-worst", "compass1-passive"):
        s = summary_of(name)
        plot_rate_and_dipole(run_preset(name), OUT / f"{name}-rates.png",
                             s["detumble_threshold_rad_s"], s["detumble_time_s"],
                             inertia=load_scenario(name).inertia)
    for name in ("compass1-lqr-ideal", "compass1-lqr-reduced-yaw", "compass1-lqr-cg-y",
                 "compass1-lqr-inverted", "compass1-lqr-outage", "compass1-passive"):
        plot_attitude(run_preset(name), OUT / f"{name}-attitude.png", "compass1-orbit",
                      [0.0, 0.0, 1.0])
    plot_attitude(run_preset("microsat-mission"), OUT / "microsat-mission-attitude.png",
                  "nadir-x-orbit", [1.0, 0.0, 0.0])
    plot_actuators(run_preset("microsat-mission"), OUT / "microsat-mission-actuators.png")
    budget = knowledge_budget(load_scenario("cubesat-3u-mekf"))["star_tracker"]
    plot_knowledge(run_preset("cubesat-3u-mekf"), OUT / "cubesat-3u-mekf-knowledge.png",
                   budget["sigma_att_body_deg"])


if __name__ == "__main__":
    main()
