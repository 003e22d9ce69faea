"""The ``adcskit`` command line."""

import sys
from pathlib import Path

import typer

app = typer.Typer(
    help="adcskit: simulate and design small-satellite attitude determination and control.",
    no_args_is_help=True, add_completion=False, pretty_exceptions_enable=False,
)


def _fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


def _load(source: str):
    from adcskit.scenario import ScenarioError, load_scenario

    try:
        return load_scenario(source)
    except ScenarioError as exc:
        _fail(str(exc))


@app.command()
def run(
    scenario: str = typer.Argument(..., help="preset name (see `adcskit presets`) or TOML file"),
    out: Path = typer.Option(Path("runs/latest"), "--out", "-o", help="output folder"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bar or summary"),
):
    """Run a scenario: writes results.nc, summary.json and plots (rates.png,
    disturbances.png) into OUT."""
    import json
    import time

    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from adcskit.results.dataset import write_json, write_netcdf
    from adcskit.results.metrics import summary
    from adcskit.sim import run as simulate

    sc = _load(scenario)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                  TextColumn("{task.completed}/{task.total} segments"), TimeRemainingColumn(),
                  disable=quiet, transient=True) as bar:
        task = bar.add_task(sc.name, total=None)
        try:
            ds = simulate(sc, progress=lambda k, n: bar.update(task, completed=k, total=n))
        except ValueError as exc:  # dates outside the IERS or IGRF tables, TLE decay
            _fail(str(exc))
    summ = summary(ds, sc.metrics.detumble_threshold_rad_s)
    summ["total_time_s"] = time.perf_counter() - t0
    write_netcdf(ds, out / "results.nc")
    write_json(summ, out / "summary.json")
    from adcskit.report.plots import plot_disturbances, plot_rate_and_dipole

    written = ["results.nc", "summary.json", "rates.png"]
    plot_rate_and_dipole(ds, out / "rates.png", sc.metrics.detumble_threshold_rad_s,
                         summ["detumble_time_s"])
    if summ["disturbance_max_nm"]:
        plot_disturbances(ds, out / "disturbances.png")
        written.append("disturbances.png")
    if not quiet:
        typer.echo(json.dumps(summ, indent=2))
        typer.echo("wrote " + ", ".join(f"{out}/{name}" for name in written))


@app.command()
def presets():
    """List the built-in scenario presets."""
    from adcskit.scenario import load_scenario, preset_names

    for name in preset_names():
        typer.echo(f"{name:32s} {load_scenario(name).description}")


@app.command()
def show(scenario: str = typer.Argument(..., help="preset name or TOML file")):
    """Print the fully resolved scenario as TOML (accepted back by `adcskit run`)."""
    from adcskit.scenario import to_toml

    sys.stdout.write(to_toml(_load(scenario)))


def _add_design():
    from adcskit.design_cli import design_app

    app.add_typer(design_app, name="design")


_add_design()


if __name__ == "__main__":
    app()
