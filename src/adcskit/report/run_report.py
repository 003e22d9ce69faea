"""Everything ``adcskit run`` writes into its output folder."""

from pathlib import Path

import numpy as np

from adcskit.report.html import write_report
from adcskit.report.plots import (
    plot_actuators,
    plot_attitude,
    plot_disturbances,
    plot_pointing,
    plot_rate_and_dipole,
)
from adcskit.results.dataset import write_json, write_netcdf
from adcskit.results.metrics import BORESIGHTS, target_frame


def write_run(ds, scenario, summary: dict, out: Path) -> list[str]:
    """results.nc, summary.json, the PNG plots and report.html; returns the file names."""
    out.mkdir(parents=True, exist_ok=True)
    write_netcdf(ds, out / "results.nc")
    write_json(summary, out / "summary.json")
    plots = ["rates.png"]
    plot_rate_and_dipole(ds, out / "rates.png", summary["detumble_threshold_rad_s"],
                         summary["detumble_time_s"], inertia=scenario.inertia)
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
    if "pointing_error_deg" in ds:
        wheels = scenario.actuators.wheels
        plot_pointing(ds, out / "pointing.png", scenario.metrics.pointing_requirement_deg,
                      None if wheels is None else float(np.max(wheels.max_speed_rpm)),
                      tuple(m.name for m in scenario.fsw.sequence.modes))
        plots.append("pointing.png")
    write_report(out / "report.html", ds.attrs["scenario_toml"], summary,
                 [out / p for p in plots], title=f"adcskit run: {scenario.name}",
                 description=scenario.description)
    return ["results.nc", "summary.json", *plots, "report.html"]
