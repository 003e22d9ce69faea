"""Everything ``adcskit run`` writes into its output folder."""

from pathlib import Path

from adcskit.report.html import write_report
from adcskit.report.plots import (
    plot_actuators,
    plot_attitude,
    plot_disturbances,
    plot_rate_and_dipole,
)
from adcskit.results.dataset import atomic_path, write_json, write_netcdf
from adcskit.results.metrics import BORESIGHTS, finite_samples, target_frame

RUN_FILES = ("results.nc", "summary.json", "rates.png", "attitude.png", "disturbances.png",
             "actuators.png", "report.html")


def clear_previous_run(out: Path) -> None:
    """Remove what an earlier run wrote into ``out`` (so that no stale plot stays beside the
    new ones), and any temporary file it left."""
    for path in [out / name for name in RUN_FILES] + list(out.glob(".*.part*")):
        path.unlink(missing_ok=True)


def write_run(ds, scenario, summary: dict, out: Path) -> list[str]:
    """results.nc, summary.json, the PNG plots and report.html; returns the file names.
    The plots of a diverged run show it up to its last finite sample."""
    out.mkdir(parents=True, exist_ok=True)
    clear_previous_run(out)
    write_netcdf(ds, out / "results.nc")
    write_json(summary, out / "summary.json")
    if summary["diverged"]:
        ds = ds.isel(time=slice(0, max(1, finite_samples(ds))))
    plots = {"rates.png": lambda p: plot_rate_and_dipole(
        ds, p, summary["detumble_threshold_rad_s"], summary["detumble_time_s"],
        inertia=scenario.inertia)}
    frame = target_frame(scenario)
    if frame != "none":
        plots["attitude.png"] = lambda p: plot_attitude(
            ds, p, frame, scenario.metrics.boresight_body or BORESIGHTS[frame])
    if summary["disturbance_max_nm"]:
        plots["disturbances.png"] = lambda p: plot_disturbances(ds, p)
    plots["actuators.png"] = lambda p: plot_actuators(ds, p)
    for name, plot in plots.items():
        with atomic_path(out / name) as tmp:
            plot(tmp)
    write_report(out / "report.html", ds.attrs["scenario_toml"], summary,
                 [out / p for p in plots], title=f"adcskit run: {scenario.name}",
                 description=scenario.description)
    return ["results.nc", "summary.json", *plots, "report.html"]
