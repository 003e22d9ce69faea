"""The ``adcskit`` command line."""

import atexit
import os
import re
import sys
import warnings
from pathlib import Path

import typer

from adcskit._cli import fail as _fail


class OneLineTyper(typer.Typer):
    """A Typer whose every failure is one line on stderr: a bad option or input exits 2 (as
    ``_fail`` does), a fault of ours exits 1; warnings (ERFA's dubious years, for one) become
    at most one line, and only when the command succeeds. Called with the process's own
    arguments (``args`` None: the ``adcskit`` command), a command may ask for a quick exit
    (``PROCESS["quick_exit"]``): the exit handlers run and the interpreter's teardown of its
    modules, which takes 0.6-2 s after a run has used JAX, is skipped (``os._exit``)."""

    def __call__(self, args=None, prog_name="adcskit"):
        PROCESS["command_line"] = args is None
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            try:
                code = typer.main.get_command(self).main(args, prog_name=prog_name,
                                                         standalone_mode=False)
            except Exception as exc:  # noqa: BLE001  every failure: one line
                code = _one_line_error(*_describe(exc))
        code = code if isinstance(code, int) else 0
        if code == 0 and caught:
            first = str(caught[0].message).splitlines() or [""]
            typer.echo(f"warning: {first[0]}" + (f" ({len(caught)} warnings)" if len(caught) > 1
                                                  else ""), err=True)
        if PROCESS["command_line"] and PROCESS["quick_exit"]:
            atexit._run_exitfuncs()
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
        sys.exit(code)


#: the ``adcskit`` process: whether this is its command line (not a caller's ``app(args)``, nor
#: a test's runner) and whether its command asks to skip the interpreter's teardown
PROCESS = {"command_line": False, "quick_exit": False}


def _describe(exc: Exception) -> tuple[str, int]:
    """(message, exit status) of an exception that reached the command line."""
    if hasattr(exc, "format_message"):  # click's errors (typer vendors its own click)
        return exc.format_message(), getattr(exc, "exit_code", 2)
    if type(exc).__name__ == "Abort" or isinstance(exc, KeyboardInterrupt):
        return "interrupted", 130
    if isinstance(exc, OSError | RecursionError | MemoryError):
        return f"{type(exc).__name__}: {exc}", 2
    return f"internal error, please report it: {type(exc).__name__}: {exc}", 1


def _one_line_error(message: str, code: int) -> int:
    from adcskit.scenario.common import echo

    text = " ".join(message.split())
    if not text:  # no arguments: click printed the help
        return code
    typer.echo(f"error: {text if len(text) < 300 else echo(text)}", err=True)
    return code


app = OneLineTyper(
    help="adcskit: simulate and design small-satellite attitude determination and control.",
    no_args_is_help=True, add_completion=False, pretty_exceptions_enable=False,
)


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    """Warnings as one line on stderr ('warning: ...'), as errors are."""
    typer.echo(f"warning: {message}", err=True)


warnings.showwarning = _one_line_warning


def _run_dir(out: Path) -> Path:
    """``out`` checked writable and no campaign's before any work starts (exit 2 in one line
    otherwise)."""
    from adcskit.report.run_report import check_run_folder
    from adcskit.results.dataset import OutputError, check_output_dir

    try:
        check_run_folder(check_output_dir(out))
    except OutputError as exc:
        _fail(str(exc))
    return out


def _load(source: str):
    from adcskit.scenario import ScenarioError, load_scenario

    try:
        return load_scenario(source)
    except ScenarioError as exc:
        _fail(str(exc))


CONTROLLER_HELP = ("package.module:factory of your own controller (an adcskit.Controller), "
                   "replacing the scenario's [fsw]; the module is looked up in the current "
                   "folder first, as python -m does")


@app.command(short_help="Run a scenario: results.nc, summary.json, plots, report.html.")
def run(
    scenario: str = typer.Argument(..., help="preset name (see `adcskit presets`) or TOML file"),
    out: Path = typer.Option(Path("runs/latest"), "--out", "-o", help="output folder"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bar or summary"),
    seed: int = typer.Option(None, "--seed", help="the run's seed (default: simulation.seed)"),
    controller: str = typer.Option(
        None, "--controller", help=CONTROLLER_HELP),
    no_plots: bool = typer.Option(False, "--no-plots",
                                  help="no PNG plots (report.html then has no figures)"),
    no_report: bool = typer.Option(False, "--no-report", help="no report.html"),
    profile: bool = typer.Option(False, "--profile",
                                 help="print where the process's wall time went (stderr); "
                                 "summary.json has it in any case (timing)"),
    watch_files: bool = typer.Option(
        False, "--watch", help="then run again each time the scenario file, or a file its "
        "base = names, is saved, until Ctrl-C; the compiled program stays in memory, so an "
        "edited number re-runs without compiling"),
):
    """Run a scenario: writes results.nc (NetCDF), summary.json (metrics), PNG plots and a
    self-contained report.html into OUT. Dispersions, if any, are drawn from --seed. An
    earlier run's files in OUT are replaced; a campaign's folder is refused.

    Compiled programs are kept in the user's cache folder (at most 1 GiB) for the next runs:
    ADCSKIT_CACHE_DIR=path moves it, ADCSKIT_CACHE_DIR=off turns it off."""
    from adcskit.scenario.loading import preset_names

    if watch_files and (scenario in preset_names() or not Path(scenario).is_file()):
        _fail(f"--watch: {scenario!r} is not a file; expected a scenario TOML file to watch "
              "(a preset does not change: write one with base = the preset)")
    if PROCESS["command_line"]:
        # the process runs no dask: hidden (``import dask`` raises ImportError) from xarray,
        # which would import dask, dask.array and distributed (0.4-0.5 s) to learn that no
        # array of the run is dask's
        for name in ("dask", "distributed"):
            sys.modules.setdefault(name, None)

    def once(start=None):
        helper = None
        if not no_plots:  # a second process draws some figures where a core is free for it
            from adcskit.report.figure_helper import FigureHelper, spare_core

            if spare_core():
                helper = FigureHelper()  # started first: its imports overlap the run
        from adcskit.report.run_report import Stopwatch

        try:
            _run_and_write(scenario, out, quiet, seed, controller, no_plots, no_report,
                           profile, Stopwatch(start), helper)
        finally:
            if helper is not None:
                helper.close()

    try:
        if watch_files:
            _watch(scenario, once)
        else:
            once()
    finally:
        PROCESS["quick_exit"] = True  # every file written (or none): nothing left to tear down


def _watch(scenario: str, once) -> None:
    """``once()``, then ``once(now)`` each time a file of the scenario changes (polled every
    0.2 s: modification time and size, run once they hold still for a poll, so that a save in
    several writes is one change) until Ctrl-C, which ends the command with status 0. A run
    that fails has said why in one line, and the watch goes on; a scenario that does not load
    leaves the last run's files as they were."""
    import time

    from adcskit.scenario.loading import scenario_files

    def stamps(files):
        out = []
        for f in files:
            try:
                st = f.stat()
                out.append((st.st_mtime_ns, st.st_size))
            except OSError:
                out.append(None)
        return out

    def attempt(start=None):
        try:
            once(start)
        except typer.Exit:  # a bad edit or a diverged run: said in one line
            pass
        files = scenario_files(scenario)  # an edit may have named another base
        typer.echo(f"watching {', '.join(str(f) for f in files)}: Ctrl-C stops", err=True)
        return files, stamps(files)

    try:
        files, seen = attempt()
        while True:
            time.sleep(0.2)
            now = stamps(files)
            if now != seen:
                while True:  # until the save is over
                    time.sleep(0.2)
                    now, settled = stamps(files), now
                    if now == settled:
                        break
                files, seen = attempt(time.perf_counter())
    except KeyboardInterrupt:
        typer.echo("stopped watching", err=True)


def _run_and_write(scenario, out, quiet, seed, controller, no_plots, no_report, profile, watch,
                   helper):
    """The run command's work once imported (see ``run``)."""
    import json
    import time

    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from adcskit.controller import load_controller
    from adcskit.report.run_report import write_run
    from adcskit.results.dataset import OutputError, finite_json
    from adcskit.results.metrics import summary
    from adcskit.scenario import realise
    from adcskit.simulate import PROGRAMS
    from adcskit.simulate import run as simulate

    watch.lap("import")
    try:
        sc = realise(_load(scenario), seed)
        user_controller = None if controller is None else load_controller(controller)
    except ValueError as exc:  # an impossible dispersion, a seed outside the keys, a controller
        _fail(str(exc))
    _run_dir(out)
    watch.lap("scenario")
    t0 = time.perf_counter()
    inside: dict = {}
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                  TextColumn("{task.completed}/{task.total} segments"), TimeRemainingColumn(),
                  disable=quiet, transient=True) as bar:
        task = bar.add_task(sc.name, total=None)
        try:
            ds = simulate(sc, controller=user_controller, timing=inside,
                          progress=lambda k, n: bar.update(task, completed=k, total=n))
        except ValueError as exc:  # dates outside the IERS or IGRF tables, TLE decay
            _fail(str(exc))
    watch.split("results", inside)  # the rest: the initial state, the dataset
    watch.notes["compile_cache"] = PROGRAMS.last_compile["source"]
    watch.notes["compile_traced"] = PROGRAMS.last_compile["traced"]  # or its lowering kept
    summ = summary(ds, sc)
    summ["total_time_s"] = time.perf_counter() - t0
    summ["timing"] = {}
    watch.lap("metrics")
    try:
        written = write_run(ds, sc, summ, out, plots=not no_plots, report=not no_report,
                            watch=watch, helper=helper)
    except OutputError as exc:
        _fail(str(exc))
    if profile:
        typer.echo("\n".join(f"{k:>16s} {v:8.3f}" if isinstance(v, float) else f"{k:>16s} {v}"
                             for k, v in summ["timing"].items()), err=True)
    if not quiet:
        typer.echo(json.dumps(finite_json(summ), indent=2))
        typer.echo("wrote " + ", ".join(f"{out}/{name}" for name in written))
    if summ["diverged"]:
        typer.echo(f"error: the run diverged at t = {summ['diverged_at_s']:g} s (NaN or Inf in "
                   f"the state); its metrics are null, see {out}/report.html", err=True)
        raise typer.Exit(1)


@app.command()
def presets():
    """List the built-in scenario presets."""
    from adcskit.scenario import load_scenario, preset_names

    for name in preset_names():
        typer.echo(f"{name:32s} {load_scenario(name).description}")


@app.command(short_help="Print the resolved scenario as TOML (defaults marked).")
def show(scenario: str = typer.Argument(..., help="preset name or TOML file")):
    """Print the fully resolved scenario as TOML (accepted back by `adcskit run`); values
    that no file or preset gave end with `# default`."""
    from adcskit.components import computed_gains
    from adcskit.scenario import to_toml

    sc = _load(scenario)
    try:
        computed = computed_gains(sc)
    except ValueError as exc:  # a date outside IGRF-14
        _fail(str(exc))
    sys.stdout.write(to_toml(sc, mark_defaults=True))
    units = {"fsw.bdot.gain": " [A m^2 s/T]", "fsw.lqr.gains": " [columns dq1..3, dq1'..3']",
             "fsw.pointing.kp_nm": " [N m, 3x3: 2 wn^2 I]",
             "fsw.pointing.kd_nm_s": " [N m s, 3x3: 2 zeta wn I]",
             "fsw.determination.weights": " [magnetometer, Sun, horizon]",
             "fsw.determination.weights_no_horizon": " [magnetometer, Sun, horizon]"}
    for path, value in computed.items():
        sys.stdout.write(f"# computed for this spacecraft (not given): {path} = {value!r}"
                         f"{units[path]}\n")


@app.command(short_help="Re-run a run's C flight code on its logged ticks, bit for bit.")
def replay(
    results: Path = typer.Argument(..., help="results.nc of a run with fsw.controller = "
                                   "\"external\""),
    library: Path = typer.Option(None, "--library",
                                 help="the shared library (default: the one the run flew)"),
):
    """Re-run the flight code of a run with fsw.controller = "external" outside the simulator:
    a fresh instance of the library, initialised with the run's configuration and stepped
    through every logged tick's inputs. Exit status 0 when every output is the logged one bit
    for bit, 1 otherwise (docs/flight_software_in_the_loop.md)."""
    from adcskit.fsw.external import FlightCodeFault
    from adcskit.fsw.external import replay as replay_ticks

    if not results.is_file():
        _fail(f"{results}: no such file; expected a run's results.nc")
    try:
        outcome = replay_ticks(results, library)
    except KeyError:
        _fail(f"{results}: no fsw_tick_inputs; expected the results of a run with "
              "fsw.controller = \"external\"")
    except (ValueError, FlightCodeFault) as exc:
        _fail(str(exc))
    import xarray as xr

    with xr.open_dataset(results) as ds:
        flown = library or ds["fsw_config"].attrs["library"]
    typer.echo(outcome.summary(str(flown)))
    if not outcome.identical:
        raise typer.Exit(1)


@app.command(short_help="List the passes of the scenario's access targets over its run.")
def passes(scenario: str = typer.Argument(..., help="preset name or TOML file"),
           as_json: bool = typer.Option(False, "--json", help="print the passes as JSON")):
    """List when each of the scenario's access targets (its targets tables: ground points above
    their elevation mask, the Sun or inertial directions clear of their exclusion angles) is in
    view along the run's
    orbit: rise, culmination and set in seconds from epoch, and the greatest elevation in
    degrees (a direction: its angle above the Earth's limb). The same list is in summary.json
    (passes)."""
    import json

    from adcskit.ephemeris.access import access_passes

    sc = _load(scenario)
    if not sc.targets:
        _fail(f"{scenario}: no [[targets]]; expected one or more access targets")
    try:
        found = access_passes(sc)
    except ValueError as exc:  # dates outside the IERS tables, TLE decay
        _fail(str(exc))
    if as_json:
        typer.echo(json.dumps(found, indent=2))
        return

    def at(t):
        return "       -" if t is None else f"{t:8.1f}"

    for name, rows in found.items():
        typer.echo(f"{name}: {len(rows)} pass(es) in {sc.duration_s:g} s")
        if rows:
            typer.echo("     rise_s  culmination_s     set_s  max_elevation_deg")
        for p in rows:
            typer.echo(f"   {at(p['rise_s'])}       {at(p['culmination_s'])}  {at(p['set_s'])}"
                       f"  {p['max_elevation_deg']:17.3f}")


@app.command(short_help="Monte Carlo campaign: runs in vmap chunks, resumable, with a report.")
def campaign(
    scenario: str = typer.Argument(
        ..., help="preset name or TOML file; its dispersions are drawn per run"),
    runs: int = typer.Option(..., "--runs", "-n", help="number of runs"),
    out: Path = typer.Option(..., "--out", "-o", help="campaign folder"),
    chunk: int = typer.Option(64, "--chunk", "-k", help="runs per vmap batch (and per file)"),
    executor: str = typer.Option("local", "--executor",
                                 help="local, dask (a LocalCluster) or dask://HOST:PORT"),
    resume: bool = typer.Option(False, "--resume", help="continue the campaign in OUT"),
    workers: int = typer.Option(None, "--workers", "-j",
                                help="local executor: processes, at most one a chunk and one "
                                "a core (default: one a core)"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bar or table"),
    controller: str = typer.Option(
        None, "--controller", help=CONTROLLER_HELP),
):
    """Monte Carlo campaign: run i has the seed simulation.seed + i (its dispersions and
    noise). Writes OUT/campaign.nc (per-run metrics, decimated histories; rewritten
    atomically as chunks finish), OUT/summary.json (p50/p95/p99/max, failed seeds),
    plots and report.html. A killed campaign continues with --resume. OUT may not hold
    the files of an `adcskit run` (results.nc, its plots): they are refused, never mixed in
    or removed."""
    import time

    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from adcskit.campaign import CampaignError, run_campaign
    from adcskit.campaign.runner import available_cores
    from adcskit.results.dataset import OutputError
    from adcskit.scenario import ScenarioError

    sc = _load(scenario)
    t0 = time.perf_counter()
    columns = (TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
               TextColumn("runs, {task.fields[rate]}"), TimeElapsedColumn(),
               TimeRemainingColumn())
    # the bar (and its refresh thread) starts with the first chunks, once the local workers
    # are running: a process without other threads may fork them (see adcskit.campaign)
    bar = Progress(*columns, disable=quiet)
    task = bar.add_task(sc.name, total=runs, rate="-")
    start = {}

    def progress(done, total):
        if not start:
            bar.start()
            start["done"] = done
        elapsed = time.perf_counter() - t0
        rate = (done - start["done"]) / elapsed if elapsed > 0 else 0.0
        bar.update(task, completed=done, total=total, rate=f"{rate:.1f} runs/s")

    summ, refused = None, None
    try:
        summ = run_campaign(sc, runs, out, chunk=chunk, executor=executor, resume=resume,
                            progress=progress,
                            workers=available_cores() if workers is None else workers,
                            controller=controller)
    except (CampaignError, ScenarioError, OutputError) as exc:
        refused = str(exc)
    finally:
        if start:
            if refused is not None:  # refused before its first chunk: the error line alone
                bar.remove_task(task)
            bar.stop()
    if refused is not None:
        _fail(refused)
    if not quiet:
        console = Console()
        console.print(metric_table(summ, console.width))
        if any(st["runs"] and not st["p99_reliable"] for st in summ["metrics"].values()):
            typer.echo("* p99 of fewer than 100 runs: an interpolation of the largest runs")
        if summ["failed"]:
            typer.echo(f"failed seeds: {summ['failed_seeds']}")
        typer.echo(f"wrote {out}/campaign.nc, {out}/summary.json, {out}/report.html")


@app.command(short_help="Verify a scenario's requirements on a campaign: pass / fail.")
def verify(
    source: str = typer.Argument(..., help="scenario (preset or TOML file) with "
                                 "requirements, or a finished campaign's folder"),
    runs: int = typer.Option(None, "--runs", "-n", help="a scenario: runs of its campaign"),
    out: Path = typer.Option(None, "--out", "-o", help="a scenario: the campaign's folder; a "
                             "campaign folder: where to write (default: that folder)"),
    chunk: int = typer.Option(64, "--chunk", "-k", help="runs per vmap batch"),
    workers: int = typer.Option(None, "--workers", "-j", help="local processes (default: one "
                                "a core)"),
    contributions: bool = typer.Option(
        False, "--contributions", help="also rank the error sources: the campaign again with "
        "each switched off (sensor noise, misalignment, disturbances, estimator, actuator "
        "limits), one campaign each"),
    as_json: bool = typer.Option(False, "--json", help="print verification.json"),
):
    """Verify the scenario's requirements (its requirements tables, docs/requirements.md):
    per requirement the
    index at its probability level, pass or fail, the Clopper-Pearson lower bound on the
    compliance probability, the runs a zero-failure claim needs and the worst run's seed.
    Writes OUT/verification.json and a Requirements section in OUT/report.html. Exit 0: all
    pass; 1: any fails; 2: bad input."""
    from adcskit.campaign import CampaignError
    from adcskit.campaign.runner import available_cores
    from adcskit.results.dataset import OutputError
    from adcskit.scenario import ScenarioError
    from adcskit.verify import VerifyError, dumps, summary_lines
    from adcskit.verify import verify as run_verify

    if runs is not None and runs < 1:
        _fail(f"--runs {runs}: expected a positive integer")
    options = {"chunk": chunk, "workers": available_cores() if workers is None else workers}
    try:
        record = run_verify(source, out, runs, contributions, options)
    except (VerifyError, CampaignError, ScenarioError, OutputError) as exc:
        _fail(str(exc))
    if as_json:
        typer.echo(dumps(record))
    else:
        typer.echo("\n".join(summary_lines(record)))
    raise typer.Exit(0 if record["all_pass"] else 1)


def metric_table(summ: dict, width: int = 80):
    """The campaign's metrics as a rich Table ``width`` columns wide: each name broken after
    its underscores onto as many lines as it needs (never cut), the numbers whole."""
    from rich.table import Table

    name_width = max(15, width - NUMBER_COLUMNS)
    table = Table(title=f"{summ['runs']} runs, {summ['failed']} failed (runs: how many "
                  "reached the metric)", show_edge=False, pad_edge=False)
    table.add_column("metric", overflow="fold", width=name_width)
    for col in ("unit", "runs", "p50", "p95", "p99", "max"):
        table.add_column(col, no_wrap=True)
    for name, st in summ["metrics"].items():
        values = [_short(st[k]) for k in ("p50", "p95", "p99", "max")] if st["runs"] \
            else ["-"] * 4
        if st["runs"] and not st["p99_reliable"]:
            values[2] += "*"
        table.add_row(wrap_at_underscores(name, name_width), st["units"], str(st["runs"]),
                      *values)
    return table


def _short(value: float) -> str:
    """Four significant digits in at most 9 characters (three where four do not fit)."""
    text = f"{value:.4g}"
    return text if len(text) <= 9 else f"{value:.3g}"


def wrap_at_underscores(name: str, width: int) -> str:
    """``name`` on lines of at most ``width`` characters, broken after underscores (a part
    longer than a line is cut into lines)."""
    lines, line = [], ""
    for part in re.findall(r"[^_]*_|[^_]+$", name):
        while len(part) > width:
            if line:
                lines.append(line)
                line = ""
            lines.append(part[:width])
            part = part[width:]
        if len(line) + len(part) > width:
            lines.append(line)
            line = ""
        line += part
    return "\n".join([*lines, line] if line else lines)


#: what the table's columns other than the metric's name take: unit (6), runs (4), four
#: numbers of at most 9 characters (-1.23e-08) and p99's flag, and the separators
NUMBER_COLUMNS = 6 + 4 + 4 * 9 + 1 + 6 * 3


def _row_ids() -> str:
    from adcskit.validation import ROWS

    return ", ".join(r.id for r in ROWS)


@app.command(short_help="Reproduce the documents' published results (pass / differs / fail).")
def validate(
    as_json: bool = typer.Option(False, "--json", help="print the rows as a JSON list"),
    only: list[str] = typer.Option(None, "--only", help="row id (repeatable); default: all. "
                                   "Rows: " + _row_ids()),
):
    """Reproduce the published results of both documents and print quantity, published
    value, adcskit value, tolerance and verdict (pass / differs, with its reason / fail).
    Runs every preset it needs: a few minutes."""
    import json

    from rich.console import Console
    from rich.progress import Progress
    from rich.table import Table

    from adcskit.validation import KINDS, ROWS, evaluate

    known = {r.id for r in ROWS}
    if only and not set(only) <= known:
        _fail(f"--only {sorted(set(only) - known)}: unknown row; expected any of: "
              + ", ".join(r.id for r in ROWS))
    with Progress(transient=True, disable=as_json) as bar:
        task = bar.add_task("validating", total=len(only) if only else len(ROWS))
        rows = evaluate(set(only) if only else None,
                        progress=lambda k, n, rid: bar.update(task, completed=k,
                                                              description=rid))
    if as_json:
        typer.echo(json.dumps(rows, indent=2))
    else:
        colour = {"pass": "green", "differs": "yellow", "fail": "red"}
        for kind, title in KINDS.items():
            mine = [r for r in rows if r["kind"] == kind]
            if not mine:
                continue
            passed = sum(r["status"] == "pass" for r in mine)
            table = Table(title=f"{title}: {passed} of {len(mine)} pass")
            for col in ("source", "quantity", "published", "adcskit", "tolerance", "status"):
                table.add_column(col)
            for r in mine:
                value = f"{r['adcskit']:.5g}" + (f" ({r['detail']})" if r["detail"] else "")
                table.add_row(r["source"], r["quantity"] + (f" [{r['unit']}]" if r["unit"] != "-"
                              else ""), r["published"], value, r["tolerance"],
                              f"[{colour[r['status']]}]{r['status']}[/]")
            Console().print(table)
        for r in rows:
            if r["status"] != "pass":
                typer.echo(f"{r['id']} ({r['status']}): {r['reason']}")
            if r["note"]:
                typer.echo(f"{r['id']} (note): {r['note']}")
    if any(r["status"] == "fail" for r in rows):
        raise typer.Exit(1)


def _add_design():
    from adcskit.design_cli import design_app

    app.add_typer(design_app, name="design")


_add_design()


if __name__ == "__main__":
    app()
