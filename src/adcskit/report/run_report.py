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
    CAMPAIGN_LOCK,
    CAMPAIGN_MARKS,
    RUN_FILES,
    OutputError,
    atomic_path,
    label_from_name,
    lock_held,
    refuse_outputs_of,
    remove_temporaries,
    unit_from_name,
    write_json,
    write_netcdf,
)
from adcskit.results.metrics import BORESIGHTS, finite_samples, target_frame  # noqa: E402
from adcskit.scenario.laws import controller_rules  # noqa: E402


def check_run_folder(out: Path) -> None:
    """Refuse a campaign's folder (an ``OutputError``): a run would overwrite its summary.json
    and report.html."""
    refuse_outputs_of(out, CAMPAIGN_MARKS, "a campaign")
    if lock_held(out / CAMPAIGN_LOCK):
        raise OutputError(f"--out {str(out)!r}: a campaign is writing into it (campaign.lock "
                          "is held); expected another folder")


def clear_previous_run(out: Path) -> None:
    """Remove what an earlier run wrote into ``out`` (so that no stale plot stays beside the
    new ones), and the temporary files of those names a killed run left."""
    for name in RUN_FILES:
        (out / name).unlink(missing_ok=True)
    remove_temporaries(out, RUN_FILES)


def write_run(ds, scenario, summary: dict, out: Path) -> list[str]:
    """results.nc, summary.json, the PNG plots and report.html; returns the file names.
    The plots of a diverged run show it up to its last finite sample."""
    out.mkdir(parents=True, exist_ok=True)
    check_run_folder(out)  # again: a campaign may have begun there during the run
    clear_previous_run(out)
    write_netcdf(ds, out / "results.nc")
    write_json(summary, out / "summary.json")
    if summary["diverged"]:
        ds = ds.isel(time=slice(0, max(1, finite_samples(ds))))
    detumbles = controller_rules(scenario).detumbles(scenario)
    plots = {"rates.png": lambda p: plot_rate_and_dipole(
        ds, p, summary["detumble_threshold_rad_s"],
        summary["detumble_time_s"] if detumbles else None, inertia=scenario.inertia)}
    frame = target_frame(scenario)
    if frame != "none":
        plots["attitude.png"] = lambda p: plot_attitude(
            ds, p, frame, scenario.metrics.boresight_body or BORESIGHTS[frame])
    if summary["disturbance_max_nm"]:
        plots["disturbances.png"] = lambda p: plot_disturbances(ds, p)
    plots["actuators.png"] = lambda p: plot_actuators(ds, p)
    if "latitude" in ds:
        plots["ground_track.png"] = lambda p: plot_ground_track(ds, p)
    if "sigma_att_deg" in ds:  # an estimator ran
        plots["knowledge.png"] = lambda p: plot_knowledge(ds, p)
    if "pointing_error_deg" in ds:
        wheels = scenario.actuators.wheels
        plots["pointing.png"] = lambda p: plot_pointing(
            ds, p, scenario.metrics.pointing_requirement_deg,
            None if wheels is None else float(np.max(wheels.max_speed_rpm)),
            tuple(m.name for m in scenario.fsw.sequence.modes))
    for name, plot in plots.items():
        with atomic_path(out / name) as tmp:
            plot(tmp)
    table = {k if unit_from_name(k) == "1" else label_from_name(k): v for k, v in summary.items()}
    write_report(out / "report.html", ds.attrs["scenario_toml"], table,
                 [out / p for p in plots], title=f"adcskit run: {scenario.name}",
                 description=scenario.description)
    return ["results.nc", "summary.json", *plots, "report.html"]
