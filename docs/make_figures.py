"""Regenerate the figures of docs/validation.md from the presets' runs.

    .venv/bin/python docs/make_figures.py
"""

from pathlib import Path

from adcskit.report.plots import plot_actuators, plot_attitude, plot_rate_and_dipole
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


def design_tool_figures():
    """The design tools' plots (Gießelmann Figs. 3.4-3.7 and 4.9)."""
    from adcskit.design.coil_driver import plot_step_responses
    from adcskit.design.field_maps import field_maps, plot_field_maps

    plot_field_maps(field_maps(), OUT)
    plot_step_responses(OUT / "coil-driver-step.png")


if __name__ == "__main__":
    main()
    design_tool_figures()
