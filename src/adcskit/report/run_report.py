"""Everything ``adcskit run`` writes into its output folder."""

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")  # files only: no display needed
from adcskit.report.html import write_report  # noqa: E402
from adcskit.report.plots import (  # noqa: E402
    plot_actuators,
    plot_attitude,
    plot_disturbances,
    plot_ground_track,
    plot_knowledge,
    plot_pointing,
    plot_rate_and_dipole,
)
from adcskit.results.dataset import (  # noqa: E402
    label_from_name,
    unit_from_name,
    write_json,
    write_netcdf,
)
from adcskit.results.metrics import BORESIGHTS, target_frame  # noqa: E402


def write_run(ds, scenario, summary: dict, out: Path) -> list[str]:
    """results.nc, summary.json, the PNG plots and report.html; returns the file names."""
    out.mkdir(parents=True, exist_ok=True)
    write_netcdf(ds, out / "results.nc")
    write_json(summary, out / "summary.json")
    plots = ["rates.png"]
    detumbles = scenario.fsw.controller == "bdot" or (
        scenario.fsw.controller == "detumble-track" and scenario.fsw.initial_mode == "detumble")
    plot_rate_and_dipole(ds, out / "rates.png", summary["detumble_threshold_rad_s"],
                         summary["detumble_time_s"] if detumbles else None,
                         inertia=scenario.inertia)
    frame = target_frame(scenario)
    if frame != "none":
        plot_attitude(ds, out / "attitude.png", frame,
                      scenario.metrics.boresight_body or BORESIGHTS[frame])
        plots.append("attitude.png")
    if summary["disturbance_max_nm"]:
        plot_disturbances(ds, out / "disturbances.png")
        plots.append("disturbances.png")
    plot_actuators(ds, out / "actuators.png")
    plots.append("actuators.png")
    if "latitude" in ds:
        plot_ground_track(ds, out / "ground_track.png")
        plots.append("ground_track.png")
    if "sigma_att_deg" in ds:  # an estimator ran
        plot_knowledge(ds, out / "knowledge.png")
        plots.append("knowledge.png")
    if "pointing_error_deg" in ds:
        wheels = scenario.actuators.wheels
        plot_pointing(ds, out / "pointing.png", scenario.metrics.pointing_requirement_deg,
                      None if wheels is None else float(np.max(wheels.max_speed_rpm)),
                      tuple(m.name for m in scenario.fsw.sequence.modes))
        plots.append("pointing.png")
    table = {k if unit_from_name(k) == "1" else label_from_name(k): v for k, v in summary.items()}
    write_report(out / "report.html", ds.attrs["scenario_toml"], table,
                 [out / p for p in plots], title=f"adcskit run: {scenario.name}",
                 description=scenario.description)
    return ["results.nc", "summary.json", *plots, "report.html"]


