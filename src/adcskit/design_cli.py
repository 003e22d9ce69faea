"""``adcskit design TOOL``: the analyses of the two documents, as tables or JSON."""

import json
import math
import os
from pathlib import Path

import numpy as np
import typer

design_app = typer.Typer(help="Design and analysis tools (stability, LQR + Floquet, gains, "
                         "sizing, budgets).", no_args_is_help=True)

PresetOpt = typer.Option(None, "--preset", help="compass1, microsat, microsat-stowed or a "
                         "scenario preset")
FileOpt = typer.Option(None, "--file", help="scenario TOML file")
JsonOpt = typer.Option(False, "--json", help="print one JSON object and nothing else")
PlotOpt = typer.Option(None, "--plot", help="write a plot (PNG)")


def _fail(message):
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


def _finite(**options):
    """Refuse a NaN or infinite option (click reads "nan" and "inf" as floats)."""
    for name, value in options.items():
        if not math.isfinite(value):
            _fail(f"--{name.replace('_', '-')} {value}: expected a finite number")


def _plot_path(plot: Path | None) -> Path | None:
    """``--plot``'s folder must exist and be writable before the analysis runs."""
    if plot is not None:
        if plot.suffix.lower() != ".png":
            _fail(f"--plot {str(plot)!r}: expected a file name ending in .png")
        folder = plot.parent
        if not folder.is_dir():
            _fail(f"--plot {str(plot)!r}: no folder {str(folder)!r}; expected an existing folder")
        if plot.is_dir():
            _fail(f"--plot {str(plot)!r}: a folder; expected a PNG file name")
        if not os.access(folder, os.W_OK):
            _fail(f"--plot {str(plot)!r}: folder not writable")
    return plot


def _case(preset, file):
    from adcskit.design.presets import design_case
    from adcskit.scenario import ScenarioError

    if preset is not None and file is not None:
        _fail(f"--preset {preset!r} and --file {str(file)!r}: expected one of them, not both")
    try:
        return design_case(preset, file)
    except ScenarioError as exc:
        _fail(str(exc))


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        if np.iscomplexobj(x):
            return [[float(v.real), float(v.imag)] for v in x.ravel()]
        return x.tolist()
    if isinstance(x, complex | np.complexfloating):
        return [float(x.real), float(x.imag)]
    if isinstance(x, np.floating | np.integer | np.bool_):
        return x.item()
    return x


def _emit(result, as_json):
    from adcskit.results.dataset import finite_json

    result = _jsonable(result)
    if as_json:
        typer.echo(json.dumps(finite_json(result), allow_nan=False))
        return
    for key, value in result.items():
        if isinstance(value, dict):
            typer.echo(f"{key}:")
            for k, v in value.items():
                typer.echo(f"  {k:28s} {v}")
        else:
            typer.echo(f"{key:30s} {value}")


def _check_inertia(I):
    ev = np.linalg.eigvalsh(np.diag(I))
    if ev[0] <= 0 or ev[0] + ev[1] < ev[2]:
        _fail(f"--preset/--file inertia {list(I)}: expected a positive-definite inertia obeying "
              "the triangle inequality")


@design_app.command("gg-stability")
def gg_stability_cmd(preset: str = PresetOpt, file: Path = FileOpt, json_: bool = JsonOpt,
                     plot: Path = PlotOpt):
    """Gravity-gradient stability: sigma_1..3, Beletsky conditions, region, libration."""
    from adcskit.design.stability import gg_stability, plot_sigma_plane

    plot = _plot_path(plot)
    c = _case(preset, file)
    _check_inertia(c.inertia_body)
    r = gg_stability(*c.orbit_inertia, c.mean_motion)
    if plot:
        plot_sigma_plane(r, plot, c.name)
    _emit(r, json_)


@design_app.command("linear-model")
def linear_model_cmd(preset: str = PresetOpt, file: Path = FileOpt, json_: bool = JsonOpt):
    """Quaternion state-space F (eq. 2.70) and the small-angle Euler model with its poles."""
    from adcskit.design.linear import open_loop_poles, small_angle_model
    from adcskit.design.lqr import averaged_control_input_analytic, plant_matrix

    c = _case(preset, file)
    _check_inertia(c.inertia_body)
    A, B = small_angle_model(c.inertia_body, c.mean_motion)
    _emit({"F": plant_matrix(c.orbit_inertia, c.mean_motion),
           "G_avg": averaged_control_input_analytic(c.orbit_inertia, c.semi_major_axis_m,
                                                    c.incl_mag_rad, c.b0_t),
           "euler_A": A, "euler_B": B, "open_loop_poles": open_loop_poles(A)}, json_)


@design_app.command("pole-placement")
def pole_placement_cmd(preset: str = PresetOpt, file: Path = FileOpt,
                       poles: str = typer.Option("-0.02+0.1j,-0.02-0.1j,-0.01+0.06j,"
                                                 "-0.01-0.06j,-0.05+0.1j,-0.05-0.1j",
                                                 "--poles", help="comma-separated poles"),
                       json_: bool = JsonOpt):
    """K of u = -K x placing the small-angle model's poles (default: Pareschi eq. 44)."""
    from adcskit.design.linear import pole_placement, small_angle_model

    c = _case(preset, file)
    try:
        p = [complex(x.replace(" ", "")) for x in poles.split(",") if x.strip()]
    except ValueError:
        _fail(f"--poles {poles!r}: expected comma-separated numbers such as -0.02+0.1j")
    if not p or not all(math.isfinite(x.real) and math.isfinite(x.imag) for x in p):
        _fail(f"--poles {poles!r}: expected six finite poles (complex pairs both listed)")
    A, B = small_angle_model(c.inertia_body, c.mean_motion)
    try:
        K, placed = pole_placement(A, B, p)
    except ValueError as exc:
        _fail(f"--poles: {exc}")
    _emit({"K": K, "poles": placed}, json_)


def _lqr(c, q, k1, k2, gain):
    from adcskit.design.lqr import compass1_lqr

    _finite(q=q, k1=k1, k2=k2)
    if q <= 0:
        _fail(f"--q {q}: expected a positive tuning parameter")
    K = None
    if gain is not None:
        from adcskit.scenario import ScenarioError
        from adcskit.scenario.loading import read_text_file

        try:
            K = np.asarray(json.loads(read_text_file(Path(gain), "--gain", 1 << 16,
                                                       "a 3x6 JSON matrix")), float)
        except ScenarioError as exc:
            _fail(str(exc))
        except (ValueError, TypeError, RecursionError) as exc:
            _fail(f"--gain {gain}: {type(exc).__name__}; expected a 3x6 JSON matrix")
        if K.shape != (3, 6) or not np.isfinite(K).all():
            _fail(f"--gain {gain}: shape {K.shape}; expected a 3x6 JSON matrix of finite numbers")
    try:
        return compass1_lqr(c.orbit_inertia, c.semi_major_axis_m, c.incl_mag_rad, c.b0_t, q, k1,
                            k2, K)
    except ValueError as exc:  # numpy's LinAlgError among them: no solvable Riccati equation
        _fail(f"--q {q}, --k1 {k1}, --k2 {k2}: the LQR design fails ({type(exc).__name__}: "
              f"{exc}); expected weights that give a solvable Riccati equation")


@design_app.command("lqr")
def lqr_cmd(preset: str = PresetOpt, file: Path = FileOpt,
            q: float = typer.Option(20000.0, "--q", help="tuning parameter q of eq. 5.44"),
            k1: float = typer.Option(0.001, "--k1"), k2: float = typer.Option(1e-5, "--k2"),
            gain: Path = typer.Option(None, "--gain", help="evaluate this K (3x6 JSON) instead"),
            json_: bool = JsonOpt):
    """Magnetic LQR: averaged G (eq. 5.42), Q (5.44), ARE (5.32), K (5.31), Floquet."""
    c = _case(preset, file)
    _check_inertia(c.inertia_body)
    r = _lqr(c, q, k1, k2, gain)
    out = {"K": r["K"], "G_avg": r["G_avg"], "floquet_multipliers": r["floquet_multipliers"],
           "max_multiplier_abs": r["max_multiplier_abs"]}
    if c.name == "compass1":
        from adcskit.design.lqr import averaged_control_input_igrf

        out["G_avg_igrf"] = averaged_control_input_igrf(c.orbit_inertia)
    _emit(out, json_)


@design_app.command("floquet-sweep")
def floquet_sweep_cmd(preset: str = PresetOpt, file: Path = FileOpt,
                      q_min: float = typer.Option(10.0, "--q-min"),
                      q_max: float = typer.Option(30000.0, "--q-max"),
                      points: int = typer.Option(60, "--points"),
                      json_: bool = JsonOpt, plot: Path = PlotOpt):
    """Max |multiplier| against q (Gießelmann Fig. 7.5) and the minimising q."""
    _finite(q_min=q_min, q_max=q_max)
    if not 0 < q_min < q_max:
        _fail(f"--q-min {q_min}, --q-max {q_max}: expected 0 < q_min < q_max")
    if not 2 <= points <= 10_000:
        _fail(f"--points {points}: expected 2 to 10000 points")
    plot = _plot_path(plot)
    c = _case(preset, file)
    _check_inertia(c.inertia_body)
    qs = np.unique(np.concatenate([np.geomspace(q_min, q_max, points),
                                   np.linspace(max(q_min, 0.5 * q_max), q_max, points)]))
    mu = np.array([_lqr(c, float(q), 0.001, 1e-5, None)["max_multiplier_abs"] for q in qs])
    best = float(qs[np.argmin(mu)])
    if plot:
        from adcskit.report.plots import plot_floquet_sweep

        plot_floquet_sweep(qs, mu, plot, c.name)
    stable = qs[mu < 1]
    _emit({"q": qs, "max_multiplier_abs": mu, "q_best": best,
           "stable_q_range": [float(stable.min()), float(stable.max())] if stable.size else None},
          json_)


@design_app.command("bdot-gain")
def bdot_gain_cmd(preset: str = PresetOpt, file: Path = FileOpt, json_: bool = JsonOpt):
    """B-dot gain bound (eq. 7.3) and the normalised gain k_w (Pareschi eq. 36)."""
    from adcskit.design.sizing import bdot_gain

    c = _case(preset, file)
    xi = math.radians(c.xi_deg) if c.xi_deg is not None else c.incl_mag_rad
    _emit(bdot_gain(c.m_max_am2, c.w_max_rad_s, c.b_max_t, c.mean_motion, xi,
                    min(c.inertia_body)), json_)


@design_app.command("magnetorquer")
def magnetorquer_cmd(json_: bool = JsonOpt):
    """Air-coil figures per temperature (Table 4.3), time constants (4.5), resolution (4.6)."""
    from adcskit.design.magnetorquer import coil_design, magnetorquer_table

    _emit({**magnetorquer_table(), "design_equations": coil_design()}, json_)


@design_app.command("disturbance-budget")
def disturbance_budget_cmd(altitude_km: float = typer.Option(600.0, "--altitude-km"),
                           side_m: float = typer.Option(0.1, "--side-m"),
                           json_: bool = JsonOpt):
    """Worst-case drag, solar pressure and dipole torques (Table 3.5)."""
    from adcskit.design.sizing import disturbance_budget

    _finite(altitude_km=altitude_km, side_m=side_m)
    if altitude_km <= 0 or side_m <= 0:
        _fail(f"--altitude-km {altitude_km}, --side-m {side_m}: expected positive values")
    _emit(disturbance_budget(side_m=side_m, altitude_km=altitude_km), json_)


@design_app.command("sun-coverage")
def sun_coverage_cmd(fov_deg: float = typer.Option(60.0, "--fov-half-deg"),
                     altitude_km: float = typer.Option(800.0, "--altitude-km"),
                     json_: bool = JsonOpt):
    """FOV for gapless coverage (4.52), uncovered fraction (4.53-4.60), Earth radius (4.62)."""
    from adcskit.design.sizing import sun_coverage

    _finite(fov_half_deg=fov_deg, altitude_km=altitude_km)
    if altitude_km <= 0:
        _fail(f"--altitude-km {altitude_km}: expected a positive altitude")
    if not 45 < fov_deg < 90:
        _fail(f"--fov-half-deg {fov_deg}: expected 45 < FOV/2 < 90 for the five-head geometry")
    _emit(sun_coverage(fov_deg, altitude_km), json_)


@design_app.command("dipole-field")
def dipole_field_cmd(date: str = typer.Option("2005-01-01", "--date", help="YYYY-MM-DD"),
                     json_: bool = JsonOpt):
    """B0, dipole co-elevation and longitude, magnetic-equator inclination (eq. 3.16-3.18)."""
    import erfa

    from adcskit.design.sizing import dipole_field

    try:
        y, m, d = (int(x) for x in date.split("-"))
        jd = sum(erfa.cal2jd(y, m, d))
    except Exception:
        _fail(f"--date {date!r}: expected YYYY-MM-DD")
    try:
        result = dipole_field(jd)
    except ValueError as exc:  # outside the IGRF epochs
        _fail(f"--date {date!r}: {exc}")
    _emit(result, json_)


@design_app.command("sensor-accuracy")
def sensor_accuracy_cmd(preset: str = typer.Option("microsat-sensor-accuracy", "--preset"),
                        file: Path = FileOpt, json_: bool = JsonOpt):
    """E[phi] and sigma_phi of each sensor's angular error (Pareschi §8, Table 6)."""
    from adcskit import run
    from adcskit.design.sensor_accuracy import sensor_accuracy
    from adcskit.scenario import ScenarioError, load_scenario

    try:
        sc = load_scenario(file or preset)
    except ScenarioError as exc:
        _fail(str(exc))
    _emit(sensor_accuracy(run(sc)), json_)
