"""Plot helpers: figures returned, a notebook's axes accepted, eclipse where the Earth's
shadow is, orbits from the state."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402

from adcskit.constants import MU_EARTH, R_EARTH_EQUATORIAL  # noqa: E402
from adcskit.report import plots  # noqa: E402


def circular_orbit(beta_deg, altitude_m=520e3, n=20000):
    """One circular orbit in the x-y plane, the Sun at beta above it."""
    r = R_EARTH_EQUATORIAL + altitude_m
    period = 2 * np.pi * np.sqrt(r**3 / MU_EARTH)
    t = np.linspace(0, period, n, endpoint=False)
    u = 2 * np.pi * t / period
    pos = r * np.stack([np.cos(u), np.sin(u), 0 * u], -1)
    vel = np.sqrt(MU_EARTH / r) * np.stack([-np.sin(u), np.cos(u), 0 * u], -1)
    b = np.radians(beta_deg)
    sun = np.tile([np.cos(b), 0.0, np.sin(b)], (n, 1))
    ds = xr.Dataset({"r_eci": (("time", "axis"), pos), "v_eci": (("time", "axis"), vel),
                     "sun_eci": (("time", "axis"), sun)}, coords={"time": t})
    return ds, r, period


@pytest.mark.parametrize("beta_deg", [0.0, 30.0, 60.0])
def test_eclipse_fraction_is_the_cylinder_formula(beta_deg):
    """Time in a cylindrical shadow per orbit: (1/pi) acos(sqrt(h^2 + 2 R h) / (r cos beta))
    (e.g. Wertz, Space Mission Engineering, eclipse of a circular orbit)."""
    ds, r, period = circular_orbit(beta_deg)
    h = r - R_EARTH_EQUATORIAL
    arg = np.sqrt(h**2 + 2 * R_EARTH_EQUATORIAL * h) / (r * np.cos(np.radians(beta_deg)))
    expected = np.arccos(arg) / np.pi if arg < 1 else 0.0
    assert plots.eclipse_mask(ds).mean() == pytest.approx(expected, abs=2 / ds.sizes["time"])
    assert plots.orbital_period_s(ds) == pytest.approx(period, rel=1e-12)


def test_helpers_return_figures_and_draw_into_given_axes():
    from adcskit import run
    from adcskit.scenario import load_scenario

    sc = load_scenario("compass1-detumble-ideal").model_copy(deep=True)
    sc.simulation.duration_orbits, sc.simulation.duration_s = None, 60.0
    ds = run(sc)
    fig = plots.plot_rate_and_dipole(ds, inertia=sc.inertia)
    assert isinstance(fig, matplotlib.figure.Figure) and len(fig.axes) >= 3
    own, axes = plt.subplots(2, 1)
    assert plots.plot_attitude(ds, frame="compass1-orbit", ax=axes) is own
    assert axes[0].get_lines()  # drawn into the caller's axes
    _, one = plt.subplots()
    assert plots.plot_ground_track(ds, ax=one) is one.figure
    with pytest.raises(ValueError, match="expected 2"):
        plots.plot_attitude(ds, frame="compass1-orbit", ax=[one])
    plt.close("all")


def _inside(inner, outer, tol_px=1.0) -> bool:
    return (inner.x0 >= outer.x0 - tol_px and inner.y0 >= outer.y0 - tol_px
            and inner.x1 <= outer.x1 + tol_px and inner.y1 <= outer.y1 + tol_px)


@pytest.mark.parametrize("preset", ["cubesat-3u", "compass1-detumble"])
def test_every_figure_of_a_run_keeps_its_text_on_the_page_and_off_the_next_panel(preset,
                                                                                  tmp_path):
    """Each figure ``adcskit run`` writes (time stacks with twin and secondary axes, offset
    texts, titles; the ground track), as written: what each panel draws (tick labels, axis
    labels, title, legend, twin and orbit axes) lies inside the figure and reaches into no
    other row's axes."""
    import json

    from adcskit import run
    from adcskit.report.figure_helper import draw_figure
    from adcskit.report.run_report import _figure_jobs
    from adcskit.results.metrics import summary
    from adcskit.scenario import scenario_from_dict

    sc = scenario_from_dict({"base": preset, "simulation": {"duration_s": 1200.0}})
    ds = run(sc)
    summ = json.loads(json.dumps(summary(ds, sc), default=float))
    jobs = _figure_jobs(ds, sc, summ)
    assert len(jobs) >= 4
    for name, (function, kwargs) in jobs.items():
        draw_figure(ds, (name, function, kwargs, tmp_path / name))
        fig = getattr(plots, function)(ds, **kwargs)  # the same figure, kept open
        fig.set_dpi(plots.DPI)
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        grid = [ax for ax in fig.axes if ax.get_subplotspec() is not None]
        for ax in grid:
            deco = ax.get_tightbbox(r)  # what it draws: labels, ticks, title, legend, ...
            assert _inside(deco, fig.bbox), (name, ax.get_ylabel(), deco, fig.bbox)
            for other in grid:
                if other.get_subplotspec().rowspan.start == ax.get_subplotspec().rowspan.start:
                    continue
                area = other.get_window_extent(r)
                overlap = min(deco.y1, area.y1) - max(deco.y0, area.y0)
                assert overlap <= 1.0, (name, ax.get_ylabel(), other.get_ylabel(), overlap)
        plt.close(fig)
