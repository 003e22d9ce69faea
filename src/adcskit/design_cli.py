"""``adcskit design TOOL``: the analyses of the two documents, as tables or JSON."""

import json
import math
import os
from pathlib import Path

import typer

from adcskit._cli import fail as _fail

design_app = typer.Typer(help="Design and analysis tools (stability, LQR + Floquet, gains, "
                         "sizing, budgets, field maps, coil driver, magnetometer, "
                         "torsion pendulum, attitude knowledge) and gains tuned through the "
                         "closed loop (tune). From Python: adcskit.design.",
                         no_args_is_help=True)

PresetOpt = typer.Option(None, "--preset", help="compass1, microsat, microsat-stowed or a "
                         "scenario preset")
FileOpt = typer.Option(None, "--file", help="scenario TOML file")
JsonOpt = typer.Option(False, "--json", help="print one JSON object and nothing else")
PlotOpt = typer.Option(None, "--plot", help="write a plot (PNG)")


def _finite(**options):
    """Refuse a NaN or infinite option (click reads "nan" and "inf" as floats)."""
    for name, value in options.items():
        if not math.isfinite(value):
            _fail(f"--{name.replace('_', '-')} {value}: expected a finite number")


MAX_ALTITUDE_KM = 1e6  # the Earth's sphere of influence: 0.9e6 km
MAX_SIDE_M = 1e3


def _at_most(**options):
    """Refuse an option given (not None) above its limit: ``name=(value, limit)``."""
    for name, (value, limit) in options.items():
        if value is not None and value > limit:
            _fail(f"--{name.replace('_', '-')} {value}: expected at most {limit:g}")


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
    from adcskit.calculators.presets import design_case
    from adcskit.scenario import ScenarioError

    if preset is not None and file is not None:
        _fail(f"--preset {preset!r} and --file {str(file)!r}: expected one of them, not both")
    try:
        return design_case(preset, file)
    except (ScenarioError, ValueError) as exc:  # ValueError: a date outside IGRF-14
        _fail(str(exc))


def _jsonable(x):
    import numpy as np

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


# units of the printed values whose names do not carry them
UNITS = {"c_bound": "A m^2 s/T (|C| at most)", "gain_c": "A m^2 s/T (m = C dB/dt)",
         "k_w": "kg m^2/s", "K": "(u = -K x; columns dq1..3, dq1'..3')", "q_best": "(eq. 5.44)",
         "uncovered_sr": "sr", "earth_sr": "sr", "uncovered_fraction": "(of the sphere)",
         "mean_motion_rad_s": "", "b0_nt": "", "region": "",
         "saturation_error_deg": "(none: the torque stays below the wheels' limit at any error)"}


def _text(value) -> str:
    if isinstance(value, float):
        return f"{value:+.6g}"
    if isinstance(value, list) and any(isinstance(v, float) for v in value) and all(
            isinstance(v, float) or v is None for v in value):
        return "[" + ", ".join("none" if v is None else f"{v:+.6g}" for v in value) + "]"
    return str(value)


def _emit(result, as_json):
    """One JSON object (--json), or one line per value with its sign and unit."""
    from adcskit.results.dataset import finite_json

    result = _jsonable(result)
    if as_json:
        typer.echo(json.dumps(finite_json(result), allow_nan=False))
        return
    _emit_table(result, 0)


def _emit_table(table: dict, depth: int) -> None:
    pad = "  " * depth
    for key, value in table.items():
        if isinstance(value, dict):
            typer.echo(f"{pad}{key}:")
            _emit_table(value, depth + 1)
        else:
            typer.echo(f"{pad}{key:{30 - len(pad)}s} {_text(value)} {UNITS.get(key, '')}".rstrip())


def _check_inertia(I):
    import numpy as np

    ev = np.linalg.eigvalsh(np.diag(I))
    if ev[0] <= 0 or ev[0] + ev[1] < ev[2]:
        _fail(f"--preset/--file inertia {list(I)}: expected a positive-definite inertia obeying "
              "the triangle inequality")


@design_app.command("gg-stability")
def gg_stability_cmd(preset: str = PresetOpt, file: Path = FileOpt, json_: bool = JsonOpt,
                     plot: Path = PlotOpt):
    """Gravity-gradient stability: sigma_1..3, Beletsky conditions, region, libration."""
    from adcskit.calculators.stability import gg_stability, plot_sigma_plane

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
    from adcskit.synthesis.linear import open_loop_poles, small_angle_model
    from adcskit.synthesis.lqr import averaged_control_input_analytic, plant_matrix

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
    from adcskit.synthesis.linear import pole_placement, small_angle_model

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
    import numpy as np

    from adcskit.synthesis.lqr import compass1_lqr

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
        from adcskit.synthesis.lqr import averaged_control_input_igrf

        out["G_avg_igrf"] = averaged_control_input_igrf(c.orbit_inertia)
    _emit(out, json_)


@design_app.command("floquet-sweep")
def floquet_sweep_cmd(preset: str = PresetOpt, file: Path = FileOpt,
                      q_min: float = typer.Option(10.0, "--q-min"),
                      q_max: float = typer.Option(30000.0, "--q-max"),
                      points: int = typer.Option(60, "--points"),
                      json_: bool = JsonOpt, plot: Path = PlotOpt):
    """Max |multiplier| against q (Gießelmann Fig. 7.5) and the minimising q."""
    import numpy as np

    _finite(q_min=q_min, q_max=q_max)
    c = _case(preset, file)
    _check_inertia(c.inertia_body)
    if not 0 < q_min < q_max:
        _fail(f"--q-min {q_min}, --q-max {q_max}: expected 0 < q_min < q_max")
    if not 2 <= points <= 10_000:
        _fail(f"--points {points}: expected 2 to 10000 points")
    plot = _plot_path(plot)
    c = _case(preset, file)
    _check_inertia(c.inertia_body)
    qs = np.unique(np.concatenate([np.geomspace(q_min, q_max, points),
                                   np.linspace(max(q_min, 0.5 * q_max), q_max, points)]))
    from rich.console import Console
    from rich.progress import track

    mu = np.array([_lqr(c, float(q), 0.001, 1e-5, None)["max_multiplier_abs"]
                   for q in track(qs, description="Floquet multipliers", transient=True,
                                  console=Console(stderr=True))])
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
    from adcskit.synthesis.default_gains import bdot_bound, normalised_bdot_gain

    c = _case(preset, file)
    if c.m_max_am2 is None:
        _fail(f"{c.name}: actuators.magnetorquer.max_dipole_am2 is not given; expected the "
              "coils' saturation dipole [A m^2], which bounds the gain (eq. 7.3)")
    xi = math.radians(c.xi_deg) if c.xi_deg is not None else c.incl_mag_rad
    bound = bdot_bound(c.m_max_am2, c.w_max_rad_s, c.b_max_t)
    _emit({"c_bound": bound, "gain_c": -bound,
           "k_w": normalised_bdot_gain(c.mean_motion, xi, min(c.inertia_body)),
           "m_max_am2": c.m_max_am2, "w_max_rad_s": c.w_max_rad_s, "b_max_t": c.b_max_t},
          json_)


def _optional_case(preset, file):
    """The spacecraft of --preset/--file, or None (the tool's document assumptions)."""
    return None if preset is None and file is None else _case(preset, file)


@design_app.command("pd-gains")
def pd_gains_cmd(preset: str = PresetOpt, file: Path = FileOpt,
                 wn: float = typer.Option(..., "--wn", help="natural frequency [rad/s]"),
                 zeta: float = typer.Option(..., "--zeta", help="damping ratio"),
                 json_: bool = JsonOpt):
    """Quaternion-feedback PD gains Kp = 2 wn^2 I, Kd = 2 zeta wn I and the settle time."""
    from adcskit.scenario import ScenarioError, load_scenario
    from adcskit.synthesis.pointing_gains import pd_gains

    if (preset is None) == (file is None):
        _fail("--preset/--file: expected exactly one scenario")
    for name, value in (("--wn", wn), ("--zeta", zeta)):
        if not (math.isfinite(value) and value > 0):
            _fail(f"{name} = {value}: expected a positive number")
    try:
        sc = load_scenario(preset if file is None else file)
    except ScenarioError as exc:
        _fail(str(exc))
    import numpy as np

    inertia = sc.spacecraft.inertia_deployed_kg_m2 or sc.spacecraft.inertia_kg_m2
    wheels = sc.actuators.wheels
    tau = None if wheels is None else float(np.min(wheels.max_torque_nm))
    _emit(pd_gains(inertia, wn, zeta, tau), json_)


@design_app.command("magnetorquer")
def magnetorquer_cmd(preset: str = PresetOpt, file: Path = FileOpt, json_: bool = JsonOpt):
    """Air-coil figures per temperature (Table 4.3), time constants (4.5), resolution (4.6);
    with --preset/--file also the coil current that spacecraft's m_max needs (I = m / NA)."""
    from adcskit.calculators.magnetorquer import coil_design, magnetorquer_table

    out = {**magnetorquer_table(), "design_equations": coil_design()}
    c = _optional_case(preset, file)
    if c is not None:
        spacecraft = {"max_dipole_am2": c.m_max_am2, "turns_area_m2": c.turns_area_m2}
        if c.turns_area_m2:
            spacecraft["current_at_max_dipole_ma"] = 1e3 * c.m_max_am2 / c.turns_area_m2
        out["spacecraft"] = spacecraft
    _emit(out, json_)


@design_app.command("disturbance-budget")
def disturbance_budget_cmd(preset: str = PresetOpt, file: Path = FileOpt,
                           altitude_km: float = typer.Option(
                               None, "--altitude-km", help="default: the orbit's, else 600"),
                           side_m: float = typer.Option(
                               None, "--side-m", help="cube side; default: the spacecraft's "
                               "geometry, else 0.1"),
                           density: float = typer.Option(
                               None, "--density-kg-m3", help="air density; default: the runs' "
                               "exponential table (Vallado 2013, Table 8-4) at the altitude; "
                               "Table 3.5 takes 6.2e-12"),
                           json_: bool = JsonOpt):
    """Worst-case drag, solar pressure and dipole torques (Table 3.5): for the spacecraft of
    --preset/--file (its altitude, box or cube, CG offset and residual dipole where given),
    otherwise Gießelmann's 10 cm cube at 600 km; the density the runs' at that altitude unless
    --density-kg-m3 is given (Table 3.5: --density-kg-m3 6.2e-12)."""
    from adcskit.calculators.sizing import box_max_projected_area_m2, disturbance_budget

    _finite(altitude_km=altitude_km or 1.0, side_m=side_m or 1.0, density_kg_m3=density or 1.0)
    _at_most(altitude_km=(altitude_km, MAX_ALTITUDE_KM), side_m=(side_m, MAX_SIDE_M))
    if density is not None and density <= 0:
        _fail(f"--density-kg-m3 {density}: expected a positive density in kg/m^3")
    c = _optional_case(preset, file)
    sides = c.box_sides_m if c is not None else None
    altitude_km = altitude_km or (c.altitude_km if c is not None else 600.0)
    if side_m is not None:
        sides = (side_m,) * 3
    sides = sides or (0.1, 0.1, 0.1)
    if altitude_km <= 0 or min(sides) <= 0:
        _fail(f"--altitude-km {altitude_km}, --side-m {side_m}: expected positive values")
    extra = {}
    if c is not None and c.cp_cg_offset_m:
        extra["cp_cg_offset_m"] = c.cp_cg_offset_m
    if c is not None and c.residual_dipole_am2:
        extra["residual_dipole_am2"] = c.residual_dipole_am2
    cube = len(set(sides)) == 1
    out = disturbance_budget(side_m=sides[0], altitude_km=altitude_km, density_kg_m3=density,
                             projected_area_m2=None if cube
                             else box_max_projected_area_m2(sides), **extra)
    _emit({"box_sides_m": list(sides), "altitude_km": altitude_km, **out}, json_)


@design_app.command("sun-coverage")
def sun_coverage_cmd(preset: str = PresetOpt, file: Path = FileOpt,
                     fov_deg: float = typer.Option(
                         None, "--fov-half-deg", help="default: the spacecraft's sun sensors' "
                         "fov_deg / 2, else 60"),
                     altitude_km: float = typer.Option(
                         None, "--altitude-km", help="default: the orbit's, else 800"),
                     json_: bool = JsonOpt):
    """FOV for gapless coverage (4.52), uncovered fraction (4.53-4.60), Earth radius (4.62)."""
    from adcskit.calculators.sizing import sun_coverage

    _finite(fov_half_deg=fov_deg or 1.0, altitude_km=altitude_km or 1.0)
    _at_most(altitude_km=(altitude_km, MAX_ALTITUDE_KM))
    c = _optional_case(preset, file)
    fov_deg = fov_deg or (c.sun_fov_half_deg if c is not None else None) or 60.0
    altitude_km = altitude_km or (c.altitude_km if c is not None else 800.0)
    if altitude_km <= 0:
        _fail(f"--altitude-km {altitude_km}: expected a positive altitude")
    if not 45 < fov_deg < 90:
        _fail(f"--fov-half-deg {fov_deg}: expected 45 < FOV/2 < 90 for the five-head geometry")
    _emit({"fov_half_deg": fov_deg, "altitude_km": altitude_km,
           **sun_coverage(fov_deg, altitude_km)}, json_)


@design_app.command("dipole-field")
def dipole_field_cmd(preset: str = PresetOpt, file: Path = FileOpt,
                     date: str = typer.Option(None, "--date", help="YYYY-MM-DD; default: the "
                                              "spacecraft's epoch, else 2005-01-01"),
                     json_: bool = JsonOpt):
    """B0, dipole co-elevation and longitude, magnetic-equator inclination (eq. 3.16-3.18)."""
    import erfa

    from adcskit.calculators.sizing import dipole_field

    c = _optional_case(preset, file)
    date = date or (c.epoch_utc[:10] if c is not None else "2005-01-01")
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
def sensor_accuracy_cmd(preset: str = typer.Option("microsat-sensor-accuracy", "--preset",
                                                   help="a scenario preset"),
                        file: Path = FileOpt, json_: bool = JsonOpt):
    """E[phi] and sigma_phi of each sensor's angular error (Pareschi §8, Table 6)."""
    from adcskit import run
    from adcskit.calculators.sensor_accuracy import sensor_accuracy
    from adcskit.scenario import ScenarioError, load_scenario

    try:
        sc = load_scenario(file or preset)
    except ScenarioError as exc:
        _fail(str(exc))
    _emit(sensor_accuracy(run(sc)), json_)


def _positive(**values):
    for name, value in values.items():
        if not value > 0 or not math.isfinite(value):
            _fail(f"--{name.replace('_', '-')} {value}: expected a positive finite number")


@design_app.command("field-maps")
def field_maps_cmd(altitude_km: float = typer.Option(700.0, "--altitude-km"),
                   date: str = typer.Option("2006-04-01", "--date", help="YYYY-MM-DD"),
                   degree: int = typer.Option(13, "--degree", help="IGRF degree and order"),
                   step_deg: float = typer.Option(1.0, "--step-deg", help="grid spacing"),
                   plot_dir: Path = typer.Option(None, "--plot-dir",
                                                 help="write the four contour plots (PNG)"),
                   json_: bool = JsonOpt):
    """IGRF world maps of F, Z (down), Y (east), X (north) in Gauss (Figs. 3.4-3.7)."""
    from adcskit.calculators.field_maps import field_maps, julian_date, plot_field_maps
    from adcskit.ephemeris.igrf import MAX_DEGREE, FieldModelError

    _positive(altitude_km=altitude_km, step_deg=step_deg)
    if not 1 <= degree <= MAX_DEGREE:
        _fail(f"--degree {degree}: expected an integer 1..{MAX_DEGREE}")
    if step_deg > 30:
        _fail(f"--step-deg {step_deg}: expected at most 30 deg")
    try:
        julian_date(date)
    except ValueError:
        _fail(f"--date {date!r}: expected YYYY-MM-DD")
    try:
        r = field_maps(altitude_km, date, degree, step_deg)
    except FieldModelError as exc:
        _fail(f"--date {date!r}: {exc}")
    out = {"extremes": r["extremes"]}
    if plot_dir:
        out["plots"] = plot_field_maps(r, plot_dir)
    _emit(out, json_)


@design_app.command("torsion-pendulum")
def torsion_pendulum_cmd(
        dipole_am2: float = typer.Option(0.08062, "--dipole-am2",
                                         help="coil dipole (Table 4.3 at 0 C: 80.62 mA m^2)"),
        field_ut: float = typer.Option(100.0, "--field-ut", help="Helmholtz field [uT]"),
        inertia_kg_m2: float = typer.Option(None, "--inertia-kg-m2",
                                            help="default: the Table 4.3 coil as a thin loop"),
        stiffness_nm_per_rad: float = typer.Option(0.0, "--stiffness-nm-per-rad"),
        wire_length_m: float = typer.Option(None, "--wire-length-m",
                                            help="suspension by the 0.15 mm copper lead of "
                                            "this free length (sets the stiffness)"),
        rel_inertia: float = typer.Option(0.01, "--rel-inertia"),
        rel_field: float = typer.Option(0.02, "--rel-field"),
        rel_period: float = typer.Option(0.001, "--rel-period"),
        json_: bool = JsonOpt):
    """Torsion-pendulum test: periods (eq. 4.28-4.29), m back (4.30), budget of J, T, B."""
    from adcskit.calculators.torsion_pendulum import (
        accuracy_budget,
        dipole_from_period,
        loop_inertia_kg_m2,
        wire_stiffness_nm_per_rad,
    )

    J = loop_inertia_kg_m2() if inertia_kg_m2 is None else inertia_kg_m2
    _positive(dipole_am2=dipole_am2, field_ut=field_ut, inertia_kg_m2=J)
    if wire_length_m is not None:
        _positive(wire_length_m=wire_length_m)
        stiffness_nm_per_rad = wire_stiffness_nm_per_rad(wire_length_m)
    for name, v in (("stiffness-nm-per-rad", stiffness_nm_per_rad), ("rel-inertia", rel_inertia),
                    ("rel-field", rel_field), ("rel-period", rel_period)):
        if not 0 <= v < math.inf:
            _fail(f"--{name} {v}: expected a non-negative finite number")
    B = field_ut * 1e-6
    r = accuracy_budget(J, dipole_am2, B, stiffness_nm_per_rad, rel_inertia, rel_field,
                        rel_period)
    _emit({"inertia_kg_m2": J, "stiffness_nm_per_rad": stiffness_nm_per_rad, **r,
           "dipole_recovered_am2": dipole_from_period(J, r["period_s"], B,
                                                      stiffness_nm_per_rad)}, json_)


@design_app.command("coil-driver")
def coil_driver_cmd(gbw_hz: float = typer.Option(1e6, "--gbw-hz",
                                                 help="amplifier gain-bandwidth (assumed)"),
                    u_max_v: float = typer.Option(4.5, "--u-max-v", help="output rail [V]"),
                    u_in_v: float = typer.Option(1.0, "--u-in-v", help="DAC step [V]"),
                    f_pwm_hz: float = typer.Option(80e3, "--f-pwm-hz"),
                    json_: bool = JsonOpt, plot: Path = PlotOpt):
    """Current source (eq. 4.33) against PWM bridge, R_c 90-160 Ohm (Fig. 4.9), Table 4.6."""
    from adcskit.calculators.coil_driver import driver_comparison

    _positive(gbw_hz=gbw_hz, u_max_v=u_max_v, u_in_v=u_in_v, f_pwm_hz=f_pwm_hz)
    if u_in_v > 2.5:
        _fail(f"--u-in-v {u_in_v}: expected at most the DAC's 2.5 V")
    r = driver_comparison(u_in_v=u_in_v, gbw_hz=gbw_hz, u_max_v=u_max_v, f_pwm_hz=f_pwm_hz)
    if plot:
        from adcskit.calculators.coil_driver import plot_step_responses

        plot_step_responses(plot, u_in_v=u_in_v, gbw_hz=gbw_hz, u_max_v=u_max_v)
    _emit(r, json_)


@design_app.command("magnetometer")
def magnetometer_cmd(json_: bool = JsonOpt):
    """Bridge, amplifiers and ADC (eq. 4.36-4.49): the figures of Tables 4.7-4.9."""
    from adcskit.calculators.magnetometer import magnetometer_performance

    _emit(magnetometer_performance(), json_)


@design_app.command("knowledge")
def knowledge_cmd(preset: str = typer.Option(None, "--preset", help="a scenario preset"),
                  file: Path = FileOpt, json_: bool = JsonOpt):
    """Steady-state attitude knowledge of the scenario's gyro with its star tracker or its
    magnetometer and Sun sensors (Farrenkopf's per-axis filter, as the MEKF assumes it)."""
    from adcskit.analysis.knowledge import knowledge_budget
    from adcskit.scenario import ScenarioError, load_scenario

    if (preset is None) == (file is None):
        _fail("give one of --preset and --file")
    try:
        sc = load_scenario(file or preset)
    except ScenarioError as exc:
        _fail(str(exc))
    if sc.sensors.gyro is None:
        _fail("sensors.gyro: missing; expected a gyro table (the knowledge budget propagates "
              "with the gyro)")
    if sc.sensors.star_tracker is None and sc.sensors.sun is None:
        _fail("sensors.star_tracker, sensors.sun: both missing; expected a star tracker or sun "
              "sensors beside the magnetometer")
    _emit(knowledge_budget(sc), json_)


@design_app.command("tune")
def tune_cmd(
    source: str = typer.Argument(..., help="scenario TOML file or preset"),
    param: list[str] = typer.Option(..., "--param", help="a scenario key to tune (repeat: "
                                    "fsw.pointing.natural_frequency_rad_s, fsw.bdot.gain, ...)"),
    objective: str = typer.Option("settling-time", "--objective", help="a metric or a weighted "
                                  "sum of them (docs/tuning.md)"),
    constraint: list[str] = typer.Option([], "--constraint", help="'METRIC <= BOUND' or "
                                         "'METRIC >= BOUND' on the worst run, or a design "
                                         "metric such as 'gain-margin >= 2' (repeat)"),
    runs: int = typer.Option(4, "--runs", help="dispersed runs in the tuning batch"),
    iterations: int = typer.Option(10, "--iterations", help="steps of the tuner"),
    statistic: str = typer.Option("mean", "--statistic", help="mean, max or cvar:A over the "
                                  "runs"),
    settle_deg: float = typer.Option(1.0, "--settle-deg", help="settling-time's threshold"),
    method: str = typer.Option("gradient", "--method", help="gradient or nelder-mead"),
    out: Path = typer.Option(Path("tuned"), "--out", help="folder for tuned.toml, "
                             "history.json, history.png, report.html"),
    verify_runs: int = typer.Option(None, "--verify-runs", help="fresh runs of the "
                                    "re-verification (default twice --runs)"),
    json_: bool = JsonOpt,
):
    """Tune scenario numbers by gradient through the closed loop over a dispersed batch;
    writes the tuned scenario (base = the original), its history and a report."""
    from adcskit.results.dataset import OutputError, check_output_dir
    from adcskit.scenario import ScenarioError
    from adcskit.tuning import TuneError, tune, write_outputs
    from adcskit.tuning.tune import make_problem

    _finite(settle_deg=settle_deg)
    if verify_runs is not None and not 1 <= verify_runs <= 4096:
        _fail(f"--verify-runs {verify_runs}: expected an integer from 1 to 4096")
    try:
        make_problem(source, param, objective, constraint, runs, statistic, settle_deg,
                     method, iterations)  # every option checked before the folder is made
        check_output_dir(out)
        result = tune(source, param, objective, constraint, runs, iterations, statistic,
                      settle_deg, method)
        record = write_outputs(result, source, out, verify_runs)
    except (TuneError, ScenarioError, OutputError) as exc:
        _fail(str(exc))
    if json_:
        typer.echo(json.dumps({k: record[k] for k in ("start", "tuned", "evaluations",
                                                       "final", "gradient_check",
                                                       "switches")}))
        return
    c = record["gradient_check"]
    if c:
        typer.echo(f"gradient check on {c['runs']} runs: relative difference "
                   f"{c['relative_difference']:.3g} against central finite differences")
    for s in record["switches"]:
        typer.echo(f"iteration {s['iteration']}: {s['reason']}")
    for k in result.problem.keys:
        typer.echo(f"{k}: {record['start'][k]:.6g} -> {record['tuned'][k]:.6g}")
    v = record["verification"]["cases"]
    typer.echo(f"objective on {record['verification']['runs']} fresh runs: "
               f"{v['start']['objective']:.6g} -> {v['tuned']['objective']:.6g}")
    for name, t in v["tuned"]["constraints"].items():
        typer.echo(f"{name}: {t['value']:.6g} ({t['operator']} {t['bound']:g}: "
                   f"{'pass' if t['pass'] else 'FAIL'})")
    for rs, rt in zip(v["start"].get("requirements", []), v["tuned"].get("requirements", []),
                      strict=True):
        typer.echo(f"requirement {rs['id']}: {rs['value']:.6g} -> {rt['value']:.6g} "
                   f"{rt['unit']} (<= {rt['bound']:g}: {'pass' if rt['pass'] else 'FAIL'})")
    typer.echo(f"wrote {out / 'tuned.toml'}, history.json, history.png, report.html")
