"""Plots a reader of the documents expects. Each helper returns its matplotlib ``Figure``;
given ``path`` it also writes a PNG, given ``ax`` (an Axes, or a sequence of them for the
stacked plots) it draws into a notebook's own axes. Every time plot shades eclipse (from the
logged Sun vector and position, cylindrical shadow) and carries orbits on a second axis."""

import matplotlib.pyplot as plt
import numpy as np

from adcskit.constants import MU_EARTH


def _figure(n_panels: int, ax, figsize, sharex=True):
    """(figure, list of n_panels axes): new ones, or the caller's ``ax``."""
    if ax is not None:
        axes = list(np.atleast_1d(ax))
        if len(axes) != n_panels:
            raise ValueError(f"ax: {len(axes)} axes given; expected {n_panels}")
        return axes[0].figure, axes
    fig, axes = plt.subplots(n_panels, 1, figsize=figsize, sharex=sharex, squeeze=False)
    return fig, list(axes[:, 0])


#: the resolution of the written figures [dots per inch]
DPI = 110
#: the space between a figure's edge, or a panel's decorations, and the next thing [points]
PAD_PT = 4.0


def _stack_layout(fig) -> None:
    """Margins and the gap between the panels of a one-column figure from one measurement of
    what each panel draws outside its axes: its tick labels and offset text, axis labels,
    title (above a top axis when it has one) and twin or secondary axes. The figure's edge and
    the next panel keep ``PAD_PT`` from them. matplotlib's constrained layout measures the same
    things over several passes (with the drawing, 0.6 s of a 1 s figure); this is one pass."""
    r = fig.canvas.get_renderer()
    width, height = fig.bbox.width, fig.bbox.height
    pad = PAD_PT * fig.dpi / 72
    left = right = 0.0
    rows: dict = {}  # row -> (extent above, extent below) of its panels [px]
    n_rows = 1
    for ax in fig.axes:
        spec = ax.get_subplotspec()
        if spec is None:
            continue
        n_rows = spec.get_gridspec().nrows
        box = ax.get_position().transformed(fig.transFigure)
        kids = [b for b in (c.get_tightbbox(r) for c in ax.child_axes) if b is not None]
        parts = [b for b in (ax.yaxis.get_tightbbox(r), ax.xaxis.get_tightbbox(r), *kids)
                 if b is not None and b.width > 0 and b.height > 0]
        if ax.get_title():  # drawn above the top axis, if any, by its pad
            t = ax.title.get_window_extent(r)
            lift = max([b.y1 for b in kids] + [box.y1]) - box.y1
            parts.append(type(t).from_bounds(t.x0, t.y0 + lift, t.width, t.height))
        left = max([left] + [box.x0 - b.x0 for b in parts])
        right = max([right] + [b.x1 - box.x1 for b in parts])
        above, below = rows.get(spec.rowspan.start, (0.0, 0.0))
        rows[spec.rowspan.start] = (max([above] + [b.y1 - box.y1 for b in parts]),
                                    max([below] + [box.y0 - b.y0 for b in parts]))
    extents = [rows.get(i, (0.0, 0.0)) for i in range(n_rows)]
    top, bottom = extents[0][0] + pad, extents[-1][1] + pad
    gap = max([extents[i][1] + extents[i + 1][0] for i in range(n_rows - 1)] + [0.0]) + 2 * pad
    panel = (height - top - bottom - gap * (n_rows - 1)) / n_rows
    fig.subplots_adjust(left=(left + pad) / width, right=1 - (right + pad) / width,
                        bottom=bottom / height, top=1 - top / height, hspace=gap / panel)


def _finish(fig, path, owned: bool):
    if owned:
        if path is not None:
            fig.set_dpi(DPI)  # laid out at the file's resolution
        _stack_layout(fig)
    if path is not None:  # a PNG at zlib level 1: 35 ms to encode a figure, 80 ms at 6 (of 310)
        png = str(path).lower().endswith(".png")
        fig.savefig(path, dpi=DPI, **({"pil_kwargs": {"compress_level": 1}} if png else {}))
    if owned and path is not None:
        plt.close(fig)
    return fig


def orbital_period_s(ds) -> float | None:
    """T = 2 pi sqrt(a^3 / mu) with a from vis-viva at the first logged state."""
    if "r_eci" not in ds or "v_eci" not in ds:
        return None
    r = np.linalg.norm(ds["r_eci"].values[0])
    v = np.linalg.norm(ds["v_eci"].values[0])
    a = 1.0 / (2.0 / r - v * v / MU_EARTH)
    return float(2 * np.pi * np.sqrt(a**3 / MU_EARTH)) if a > 0 else None


def eclipse_mask(ds) -> np.ndarray | None:
    """True where the spacecraft is in the Earth's cylindrical shadow (needs sun_eci)."""
    if "sun_eci" not in ds or "r_eci" not in ds:
        return None
    from adcskit.geometry import in_cylindrical_shadow

    return np.asarray(in_cylindrical_shadow(ds["r_eci"].values, ds["sun_eci"].values))


def _time_axis(ds):
    t = ds["time"].values
    return (t / 3600.0, 3600.0, "time since epoch [h]") if t[-1] > 4 * 3600 else \
        (t, 1.0, "time since epoch [s]")


def _decorate_time(axes, ds, scale: float, xlabel: str):
    """Eclipse shading on every panel, orbits on top, the UTC epoch in the x label."""
    t = ds["time"].values / scale
    dark = eclipse_mask(ds)
    for ax in axes:
        if dark is not None and dark.any():
            ax.fill_between(t, 0, 1, where=dark, transform=ax.get_xaxis_transform(),
                            color="0.5", alpha=0.15, lw=0, label="_eclipse")
        ax.grid(True, which="both", alpha=0.3)
    period = orbital_period_s(ds)
    if period:
        k = period / scale
        top = axes[0].secondary_xaxis("top", functions=(lambda x: x / k, lambda n: n * k))
        top.set_xlabel("orbits" + (" (grey: eclipse)" if dark is not None and dark.any()
                                   else ""))
    epoch = ds.attrs.get("epoch_utc")
    axes[-1].set_xlabel(xlabel + (f" (epoch {epoch} UTC)" if epoch else ""))


def plot_rate_and_dipole(ds, path=None, threshold_rad_s=None, detumble_time_s=None,
                         inertia=None, ax=None):
    """|w_bn| (log scale), the commanded dipole per axis and, given the inertia, the kinetic
    energy 1/2 w^T I w with the coils' total current (Gießelmann Fig. 7.1-7.4)."""
    t, scale, xlabel = _time_axis(ds)
    w = np.linalg.norm(ds["w_bn_body"].values, axis=-1)
    m = ds["m_cmd"].values
    commanded = bool(np.any(m != 0))  # a passive run has no dipole or current to show
    rows = 1 + commanded + (inertia is not None)
    fig, axes = _figure(rows, ax, (9, 3.2 * rows + 0.6))
    ax1 = axes[0]
    ax1.semilogy(t, w, color="k", lw=1.2, label="|ω_bn|")
    for k, name in enumerate("xyz"):
        ax1.semilogy(t, np.abs(ds["w_bn_body"].values[:, k]), lw=0.6, alpha=0.6,
                     label=f"|ω_{name}|")
    if threshold_rad_s is not None:
        ax1.axhline(threshold_rad_s, color="tab:red", ls="--", lw=1,
                    label=f"threshold {threshold_rad_s} rad/s")
    if detumble_time_s is not None and detumble_time_s > ds["time"].values[0]:
        ax1.axvline(detumble_time_s / scale, color="tab:red", lw=1,
                    label=f"detumbled at {detumble_time_s:.0f} s")
    ax1.set_ylabel("body rate [rad/s]")
    ax1.set_ylim(bottom=max(1e-5, w.min() / 2))
    ax1.legend(loc="upper right", fontsize=8, ncol=2)
    ax1.set_title(f"{ds.attrs.get('scenario', '')}: body rate"
                  + (" and commanded dipole" if commanded else ""), pad=28)
    if commanded:
        ax2 = axes[1]
        for k, name in enumerate("xyz"):
            ax2.plot(t, m[:, k], lw=0.7, label=f"m_{name}")
        ax2.set_ylabel("commanded dipole [A m²]")
        ax2.legend(loc="upper right", fontsize=8)
    if inertia is not None:
        I = np.diag(inertia) if np.ndim(inertia) == 1 else np.asarray(inertia)
        wb = ds["w_bn_body"].values
        energy = 0.5 * np.einsum("ni,ij,nj->n", wb, I, wb)
        ax3 = axes[-1]
        ax3.semilogy(t, np.maximum(energy, 1e-30), color="k", lw=1.0, label="kinetic energy")
        ax3.set_ylabel("kinetic energy [J]")
        if commanded and "charge_c" in ds:
            current_ma = np.gradient(ds["charge_c"].values, ds["time"].values) * 1e3
            ax4 = ax3.twinx()
            ax4.plot(t, current_ma, color="tab:orange", lw=0.6, label="coil current (sum)")
            ax4.set_ylabel("coil current [mA]", color="tab:orange")
        ax3.legend(loc="upper right", fontsize=8)
    _decorate_time(axes, ds, scale, xlabel)
    return _finish(fig, path, ax is None)


def plot_disturbances(ds, path=None, ax=None):
    """|T| of each disturbance source on a log scale, and the components of the largest."""
    torques = {var.attrs["source"]: var.values for var in ds.data_vars.values()
               if "source" in var.attrs}
    t, scale, xlabel = _time_axis(ds)
    fig, (ax1, ax2) = _figure(2, ax, (9, 7))
    peak = {}
    for n, torque in torques.items():
        mag = np.linalg.norm(torque, axis=-1)
        peak[n] = mag.max()
        ax1.semilogy(t, np.maximum(mag, 1e-30), lw=0.9, label=n.replace("_", " "))
    ax1.set_ylabel("|torque| [N m]")
    ax1.legend(loc="lower right", fontsize=8)
    ax1.set_title(f"{ds.attrs.get('scenario', '')}: disturbance torques by source", pad=28)
    floor = max(1e-30, min(v for v in peak.values() if v > 0) / 10) if any(peak.values()) else 1e-30
    ax1.set_ylim(bottom=floor)
    top = max(peak, key=peak.get)
    for k, axis in enumerate("xyz"):
        ax2.plot(t, torques[top][:, k], lw=0.8, label=f"{axis}")
    ax2.set_ylabel(f"{top.replace('_', ' ')} [N m]")
    ax2.legend(loc="upper right", fontsize=8)
    _decorate_time([ax1, ax2], ds, scale, xlabel)
    return _finish(fig, path, ax is None)


def plot_floquet_sweep(q, mu, path=None, label="", ax=None):
    """Max |characteristic multiplier| against q (Gießelmann Fig. 7.5)."""
    owned = ax is None
    fig, (ax,) = _figure(1, ax, (8, 4.5))
    ax.semilogx(q, mu, "k-", lw=1.2)
    ax.axhline(1.0, color="tab:red", ls="--", lw=1, label="stability limit |mu| = 1")
    k = int(np.argmin(mu))
    ax.plot(q[k], mu[k], "bo", label=f"minimum {mu[k]:.4f} at q = {q[k]:.0f}")
    ax.plot([20000], [0.0684], "r*", ms=12, label="published: 0.0684 at q = 20000")
    ax.set_xlabel("tuning parameter q [-]")
    ax.set_ylabel("max |eigenvalue of the monodromy matrix| [-]")
    ax.set_title(f"{label}: Floquet stability of the magnetic LQR")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    return _finish(fig, path, owned)


def plot_attitude(ds, path=None, frame: str = "compass1-orbit", boresight_body=(0, 0, 1),
                  ax=None):
    """Attitude error per axis (rotation vector of A_BT) and the payload's nadir error, the
    stacks of Gießelmann Fig. 7.6-7.16 and Pareschi Fig. 9-12."""
    from adcskit.results.metrics import attitude_error, nadir_error_deg

    t, scale, xlabel = _time_axis(ds)
    err = np.degrees(attitude_error(ds, frame))
    nadir = nadir_error_deg(ds, boresight_body)
    fig, (ax1, ax2) = _figure(2, ax, (9, 7))
    for k, name in enumerate("xyz"):
        ax1.plot(t, err[:, k], lw=0.8, label=f"α_{name}")
    ax1.set_ylabel(f"attitude error w.r.t. {frame} [deg]")
    ax1.legend(loc="upper right", fontsize=8)
    ax1.set_title(f"{ds.attrs.get('scenario', '')}: attitude and nadir pointing error", pad=28)
    ax2.plot(t, nadir, color="k", lw=0.9, label=f"boresight {list(boresight_body)} to nadir")
    if "mode" in ds and (ds["mode"].values == 2).any():  # Compass-1 outage intervals
        out = ds["mode"].values == 2
        ax2.fill_between(t, 0, nadir.max(), where=out, color="tab:orange", alpha=0.25,
                         label="determination outage")
    ax2.set_ylabel("nadir error [deg]")
    ax2.legend(loc="upper right", fontsize=8)
    _decorate_time([ax1, ax2], ds, scale, xlabel)
    return _finish(fig, path, ax is None)


def plot_actuators(ds, path=None, ax=None):
    """Applied dipole, control torque, wheel speeds and the mode flag (Pareschi Fig. 15-17)."""
    t, scale, xlabel = _time_axis(ds)
    panels = ["dipole", "torque"] + (["wheels"] if "wheel_speed" in ds else []) + (
        ["mode"] if "mode" in ds else [])
    fig, axes = _figure(len(panels), ax, (9, 2.2 * len(panels) + 1.4))
    for ax_k, panel in zip(axes, panels, strict=True):
        if panel == "dipole":
            for k, name in enumerate("xyz"):
                ax_k.plot(t, ds["m_act"].values[:, k], lw=0.7, label=f"m_{name}")
            ax_k.set_ylabel("applied dipole [A m²]")
            ax_k.set_title(f"{ds.attrs.get('scenario', '')}: actuators", pad=28)
        elif panel == "torque":
            total = ds["torque_control"].values + (
                ds["torque_wheels"].values if "torque_wheels" in ds else 0.0)
            for k, name in enumerate("xyz"):
                ax_k.plot(t, total[:, k], lw=0.7, label=f"T_{name}")
            ax_k.set_ylabel("control torque [N m]")
        elif panel == "wheels":
            speed = ds["wheel_speed"].values * 60 / (2 * np.pi)
            for k in range(speed.shape[1]):
                ax_k.plot(t, speed[:, k], lw=0.8, label=f"wheel {k + 1}")
            ax_k.set_ylabel("wheel speed [rpm]")
        else:
            mode = ds["mode"].values
            ax_k.step(t, mode, where="post", color="k", lw=0.9, label="mode")
            levels = np.unique(mode)
            ax_k.set_yticks(levels)  # integer flags, not a 0.96-1.04 axis for a constant one
            ax_k.set_ylim(levels.min() - 0.5, levels.max() + 0.5)
            ax_k.set_ylabel("mode flag")
        ax_k.legend(loc="upper right", fontsize=8)
    _decorate_time(axes, ds, scale, xlabel)
    return _finish(fig, path, ax is None)


def plot_ground_track(ds, path=None, ax=None, passes=None, targets=()):
    """Geodetic latitude against longitude (WGS-84), eclipse in grey; with ``passes`` (name ->
    list of passes, ``adcskit.ephemeris.access``) the track in view of each target drawn
    thick, and each ground target of ``targets`` (``AccessTarget``) marked."""
    owned = ax is None
    fig, (ax,) = _figure(1, ax, (9, 4.8))
    lon, lat = ds["longitude"].values, ds["latitude"].values
    jump = np.abs(np.diff(lon, prepend=lon[0])) > 180
    lon_wrapped = np.where(jump, np.nan, lon)
    ax.plot(lon_wrapped, lat, color="tab:blue", lw=0.9, label="ground track")
    dark = eclipse_mask(ds)
    if dark is not None and dark.any():
        ax.plot(lon[dark], lat[dark], ".", color="0.4", ms=1.5, label="in eclipse")
    t = ds["time"].values
    colours = iter(["tab:orange", "tab:red", "tab:purple", "tab:brown", "tab:pink"] * 10)
    for target in targets:
        colour = next(colours)
        inside = np.zeros(t.shape, bool)
        for p in (passes or {}).get(target.name, []):
            inside |= (t >= (p["rise_s"] or -np.inf)) & (t <= (p["set_s"] or np.inf))
        ax.plot(np.where(inside, lon_wrapped, np.nan), lat, color=colour, lw=3,
                label=f"{target.name} in view")
        if target.kind == "ground":
            ax.plot((target.longitude_deg + 180) % 360 - 180, target.latitude_deg, "*",
                    color=colour, ms=11, mec="k", label=target.name)
    ax.plot(lon[0], lat[0], "go", ms=5, label="start")
    ax.set_xlim(-180, 180)
    ax.set_ylim(-90, 90)
    ax.set_xticks(range(-180, 181, 60))
    ax.set_yticks(range(-90, 91, 30))
    ax.set_xlabel("longitude [deg]")
    ax.set_ylabel("geodetic latitude [deg]")
    ax.set_title(f"{ds.attrs.get('scenario', '')}: ground track")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best" if targets else "lower left", fontsize=8)
    return _finish(fig, path, owned)


def plot_knowledge(ds, path=None, expected_sigma_deg=None, ax=None):
    """The estimator's attitude error per axis (truth against estimate) inside its +-3 sigma
    bounds from the filter's covariance; ``expected_sigma_deg`` (3,), the analytic steady
    state (``adcskit design knowledge``), drawn as +-3 sigma lines beside them."""
    t, scale_t, xlabel = _time_axis(ds)
    err, sigma = ds["att_error_est_deg"].values, ds["sigma_att_deg"].values
    valid = ds["est_valid"].values.astype(bool)
    settled = sigma[valid][len(sigma[valid]) // 2:] if valid.any() else sigma
    scale, unit = (3600.0, "arcsec") if np.median(settled) < 0.05 else (1.0, "deg")
    fig, axes = _figure(3, ax, (9, 7.5))
    for k, (ax, name) in enumerate(zip(axes, "xyz", strict=True)):
        e = np.where(valid, err[:, k] * scale, np.nan)
        s3 = np.where(valid, 3 * sigma[:, k] * scale, np.nan)
        ax.plot(t, e, lw=0.6, color="tab:blue", label=f"error δθ_{name}")
        ax.plot(t, s3, lw=1.0, color="k", label="±3σ (filter)")
        ax.plot(t, -s3, lw=1.0, color="k")
        if expected_sigma_deg is not None:
            ax.axhline(3 * expected_sigma_deg[k] * scale, color="tab:red", ls="--", lw=0.9,
                       label="±3σ (analytic steady state)")
            ax.axhline(-3 * expected_sigma_deg[k] * scale, color="tab:red", ls="--", lw=0.9)
        lim = np.nanmax(np.abs(s3[len(s3) // 10:])) if np.isfinite(s3).any() else 1.0
        ax.set_ylim(-1.5 * lim, 1.5 * lim)
        ax.set_ylabel(f"[{unit}]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[0].set_title(f"{ds.attrs.get('scenario', '')}: attitude knowledge error and ±3σ")
    _decorate_time(axes, ds, scale_t, xlabel)
    return _finish(fig, path, ax is None)


def plot_pointing(ds, path=None, requirement_deg=1.0, max_speed_rpm=None, mode_names=(),
                  ax=None):
    """Pointing error with its requirement, wheel speeds with their limits, wheel momentum,
    dipole and the mode timeline; eclipse shaded."""
    t, scale, xlabel = _time_axis(ds)
    panels = ["error"] + (["speed", "momentum"] if "wheel_speed" in ds else []) + ["dipole"] + (
        ["mode"] if "mode" in ds else [])
    fig, axes = _figure(len(panels), ax, (9, 2.1 * len(panels) + 1))
    for ax, panel in zip(axes, panels, strict=True):
        if panel == "error":
            err = np.maximum(ds["pointing_error_deg"].values, 1e-6)
            ax.semilogy(t, err, color="k", lw=0.8, label="boresight error")
            ax.axhline(requirement_deg, color="tab:red", ls="--", lw=1,
                       label=f"requirement {requirement_deg} deg")
            ax.set_ylabel("pointing error [deg]")
            ax.set_title(f"{ds.attrs.get('scenario', '')}: pointing")
        elif panel == "speed":
            speed = ds["wheel_speed"].values * 60 / (2 * np.pi)
            for k in range(speed.shape[1]):
                ax.plot(t, speed[:, k], lw=0.8, label=f"wheel {k + 1}")
            if max_speed_rpm is not None:
                for sign in (1, -1):
                    ax.axhline(sign * max_speed_rpm, color="tab:red", ls="--", lw=1,
                               label="limit" if sign > 0 else None)
            ax.set_ylabel("wheel speed [rpm]")
        elif panel == "momentum":
            h = ds["h_wheels"].values * 1e3
            for k, name in enumerate("xyz"):
                ax.plot(t, h[:, k], lw=0.7, label=f"h_{name}")
            ax.plot(t, np.linalg.norm(h, axis=1), color="k", lw=0.9, label="|h_w|")
            ax.set_ylabel("wheel momentum [mN m s]")
        elif panel == "dipole":
            for k, name in enumerate("xyz"):
                ax.plot(t, ds["m_act"].values[:, k], lw=0.7, label=f"m_{name}")
            ax.set_ylabel("dipole [A m²]")
        else:
            ax.step(t, ds["mode"].values, where="post", color="k", lw=0.9, label="mode")
            if mode_names:
                ax.set_yticks(range(len(mode_names)), mode_names)
            ax.set_ylabel("mode")
        ax.legend(loc="upper right", fontsize=7, ncol=2)
    _decorate_time(axes, ds, scale, xlabel)
    return _finish(fig, path, ax is None)
