"""Regenerate the figures of docs/validation.md from the presets' runs.

    .venv/bin/python docs/make_figures.py
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from adcskit.analysis.knowledge import knowledge_budget
from adcskit.report.plots import (
    plot_actuators,
    plot_attitude,
    plot_knowledge,
    plot_rate_and_dipole,
)
from adcskit.results.metrics import attitude_error
from adcskit.scenario import load_scenario
from adcskit.validation import run_preset, summary_of

OUT = Path(__file__).parent / "img"
PLANTS = {"microsat-mission": "Pareschi eq. 32 (no ω × h_r)",
          "microsat-mission-full-plant": "physical plant (with ω × h_r)"}


def plot_wheel_gyroscopic(path):
    """The microsat design under both plants: |alpha|, the wheels' speeds and their stored
    momentum's gyroscopic torque |w x h_r| beside the control torque applied."""
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True, constrained_layout=True)
    for (name, label), colour in zip(PLANTS.items(), ("tab:blue", "tab:red"), strict=True):
        sc, ds = load_scenario(name), run_preset(name)
        t = ds["time"].values
        alpha = attitude_error(ds, "nadir-x-orbit")
        axes[0].semilogy(t, np.degrees(np.linalg.norm(alpha, axis=1)), color=colour, lw=0.8,
                         label=label)
        rpm = ds["wheel_speed"].values * 60 / (2 * np.pi)
        for k, style in enumerate(("-", ":")):
            axes[1].plot(t, rpm[:, k], color=colour, ls=style, lw=0.9,
                         label=f"{label}, {'xy'[k]} wheel")
        wheels = sc.actuators.wheels
        h_r = ds["wheel_speed"].values * wheels.rotor_inertia_kg_m2 @ np.asarray(wheels.axes)
        gyro = np.linalg.norm(np.cross(ds["w_bn_body"].values, h_r), axis=1)
        acting = "acts" if sc.dynamics.wheel_gyroscopic else "left out"
        axes[2].semilogy(t, np.maximum(gyro, 1e-9), color=colour, lw=0.8,
                         label=f"|ω × h_r| ({acting}), {label}")
    control = np.linalg.norm(run_preset("microsat-mission-full-plant")["torque_control"].values,
                             axis=1)
    axes[2].semilogy(t, control, color="k", lw=0.5, alpha=0.5,
                     label="|M_c| applied control torque, physical plant")
    axes[0].set_ylabel("|α| [deg]")
    axes[0].set_title("Microsat mission, 4 N m s RW40 wheels: the same design under two plants")
    axes[1].set_ylabel("wheel speed [rpm]")
    axes[2].set_ylabel("torque [N m]")
    axes[2].set_ylim(1e-7, 1e-2)
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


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
    plot_wheel_gyroscopic(OUT / "microsat-wheel-gyroscopic.png")


def design_tool_figures():
    """The design tools' plots (Gießelmann Figs. 3.4-3.7 and 4.9)."""
    from adcskit.calculators.coil_driver import plot_step_responses
    from adcskit.calculators.field_maps import field_maps, plot_field_maps

    plot_field_maps(field_maps(), OUT)
    plot_step_responses(OUT / "coil-driver-step.png")


if __name__ == "__main__":
    main()
    design_tool_figures()
