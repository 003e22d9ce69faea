"""Plots a reader of the documents expects, written as PNG files."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_rate_and_dipole(ds, path, threshold_rad_s=None, detumble_time_s=None, inertia=None):
    """|w_bn| (log scale), the commanded dipole per axis and, given the inertia, the kinetic
    energy 1/2 w^T I w with the coils' total current (Gießelmann Fig. 7.1-7.4)."""
    t = ds["time"].values
    w = np.linalg.norm(ds["w_bn_body"].values, axis=-1)
    m = ds["m_cmd"].values
    commanded = bool(np.any(m != 0))  # a passive run has no dipole or current to show
    rows = 1 + commanded + (inertia is not None)
    fig, axes = plt.subplots(rows, 1, figsize=(9, 3.2 * rows + 0.2), sharex=True,
                             constrained_layout=True, squeeze=False)
    axes = axes[:, 0]
    ax1 = axes[0]
    ax1.semilogy(t, w, color="k", lw=1.2, label="|ω_bn|")
    for k, name in enumerate("xyz"):
        ax1.semilogy(t, np.abs(ds["w_bn_body"].values[:, k]), lw=0.6, alpha=0.6,
                     label=f"|ω_{name}|")
    if threshold_rad_s is not None:
        ax1.axhline(threshold_rad_s, color="tab:red", ls="--", lw=1,
                    label=f"threshold {threshold_rad_s} rad/s")
    if detumble_time_s is not None and detumble_time_s > t[0]:
        ax1.axvline(detumble_time_s, color="tab:red", lw=1,
                    label=f"detumbled at {detumble_time_s:.0f} s")
    ax1.set_ylabel("body rate [rad/s]")
    ax1.set_ylim(bottom=max(1e-5, w.min() / 2))
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(loc="upper right", fontsize=8, ncol=2)
    ax1.set_title(f"{ds.attrs.get('scenario', '')}: body rate"
                  + (" and commanded dipole" if commanded else ""))
    if commanded:
        ax2 = axes[1]
        for k, name in enumerate("xyz"):
            ax2.plot(t, m[:, k] * 1e3, lw=0.7, label=f"m_{name}")
        ax2.set_ylabel("dipole [mA m²]")
        ax2.grid(True, alpha=0.3)
        ax2.legend(loc="upper right", fontsize=8)
    if inertia is not None:
        I = np.diag(inertia) if np.ndim(inertia) == 1 else np.asarray(inertia)
        wb = ds["w_bn_body"].values
        energy = 0.5 * np.einsum("ni,ij,nj->n", wb, I, wb)
        ax3 = axes[-1]
        ax3.semilogy(t, np.maximum(energy, 1e-30), color="k", lw=1.0, label="kinetic energy")
        ax3.set_ylabel("kinetic energy [J]")
        ax3.grid(True, which="both", alpha=0.3)
        if commanded:
            current_ma = np.gradient(ds["charge_c"].values, t) * 1e3
            ax4 = ax3.twinx()
            ax4.plot(t, current_ma, color="tab:orange", lw=0.6, label="coil current (sum)")
            ax4.set_ylabel("coil current [mA]", color="tab:orange")
        ax3.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time since epoch [s]")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_disturbances(ds, path):
    """|T| of each disturbance source on a log scale, and the components of the largest."""
    torques = {var.attrs["source"]: var.values for var in ds.data_vars.values()
               if "source" in var.attrs}
    t = ds["time"].values
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True, constrained_layout=True)
    peak = {}
    for n, torque in torques.items():
        mag = np.linalg.norm(torque, axis=-1)
        peak[n] = mag.max()
        ax1.semilogy(t, np.maximum(mag, 1e-30), lw=0.9, label=n.replace("_", " "))
    ax1.set_ylabel("|torque| [N m]")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(loc="lower right", fontsize=8)
    ax1.set_title(f"{ds.attrs.get('scenario', '')}: disturbance torques by source")
    floor = max(1e-30, min(v for v in peak.values() if v > 0) / 10) if any(peak.values()) else 1e-30
    ax1.set_ylim(bottom=floor)
    top = max(peak, key=peak.get)
    for k, axis in enumerate("xyz"):
        ax2.plot(t, torques[top][:, k], lw=0.8, label=f"{axis}")
    ax2.set_ylabel(f"{top.replace('_', ' ')} [N m]")
    ax2.set_xlabel("time since epoch [s]")
    ax2.grid(True, alpha=0.3)
    ax2.legend(loc="upper right", fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_floquet_sweep(q, mu, path, label=""):
    """Max |characteristic multiplier| against q (Gießelmann Fig. 7.5)."""
    fig, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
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
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _time_axis(ds):
    t = ds["time"].values
    return (t / 3600.0, "time since epoch [h]") if t[-1] > 4 * 3600 else (t, "time since epoch [s]")


def plot_attitude(ds, path, frame: str, boresight_body):
    """Attitude error per axis (rotation vector of A_BT) and the payload's nadir error, the
    stacks of Gießelmann Fig. 7.6-7.16 and Pareschi Fig. 9-12."""
    from adcskit.results.metrics import attitude_error, nadir_error_deg

    t, xlabel = _time_axis(ds)
    err = np.degrees(attitude_error(ds, frame))
    nadir = nadir_error_deg(ds, boresight_body)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True, constrained_layout=True)
    for k, name in enumerate("xyz"):
        ax1.plot(t, err[:, k], lw=0.8, label=f"α_{name}")
    ax1.set_ylabel(f"attitude error w.r.t. {frame} [deg]")
    ax1.grid(True, alpha=0.3)
    ax1.legend(loc="upper right", fontsize=8)
    ax1.set_title(f"{ds.attrs.get('scenario', '')}: attitude and nadir pointing error")
    ax2.plot(t, nadir, color="k", lw=0.9, label=f"boresight {list(boresight_body)} to nadir")
    if "mode" in ds and (ds["mode"].values == 2).any():  # Compass-1 outage intervals
        out = ds["mode"].values == 2
        ax2.fill_between(t, 0, nadir.max(), where=out, color="tab:orange", alpha=0.25,
                         label="determination outage")
    ax2.set_ylabel("nadir error [deg]")
    ax2.set_xlabel(xlabel)
    ax2.grid(True, alpha=0.3)
    ax2.legend(loc="upper right", fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_actuators(ds, path):
    """Applied dipole, control torque, wheel speeds and the mode flag (Pareschi Fig. 15-17)."""
    t, xlabel = _time_axis(ds)
    panels = ["dipole", "torque"] + (["wheels"] if "wheel_speed" in ds else []) + (
        ["mode"] if "mode" in ds else [])
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 2.2 * len(panels) + 1), sharex=True,
                             constrained_layout=True)
    for ax, panel in zip(axes, panels, strict=True):
        if panel == "dipole":
            for k, name in enumerate("xyz"):
                ax.plot(t, ds["m_act"].values[:, k], lw=0.7, label=f"m_{name}")
            ax.set_ylabel("dipole [A m²]")
            ax.set_title(f"{ds.attrs.get('scenario', '')}: actuators")
        elif panel == "torque":
            total = ds["torque_control"].values + (
                ds["torque_wheels"].values if "torque_wheels" in ds else 0.0)
            for k, name in enumerate("xyz"):
                ax.plot(t, total[:, k], lw=0.7, label=f"T_{name}")
            ax.set_ylabel("control torque [N m]")
        elif panel == "wheels":
            speed = ds["wheel_speed"].values * 60 / (2 * np.pi)
            for k in range(speed.shape[1]):
                ax.plot(t, speed[:, k], lw=0.8, label=f"wheel {k + 1}")
            ax.set_ylabel("wheel speed [rpm]")
        else:
            ax.step(t, ds["mode"].values, where="post", color="k", lw=0.9, label="mode")
            ax.set_ylabel("mode flag")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel(xlabel)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_pointing(ds, path, requirement_deg, max_speed_rpm=None, mode_names=()):
    """Pointing error with its requirement, wheel speeds with their limits, wheel momentum,
    dipole and the mode timeline; eclipse shaded."""
    t, xlabel = _time_axis(ds)
    panels = ["error"] + (["speed", "momentum"] if "wheel_speed" in ds else []) + ["dipole"] + (
        ["mode"] if "mode" in ds else [])
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 2.1 * len(panels) + 1), sharex=True,
                             constrained_layout=True)
    eclipse = ds["illumination"].values < 0.5 if "illumination" in ds else None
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
        if eclipse is not None and eclipse.any():
            ax.fill_between(t, 0, 1, where=eclipse, transform=ax.get_xaxis_transform(),
                            color="0.5", alpha=0.2, lw=0,
                            label="eclipse" if panel == "error" else None)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=2)
    axes[-1].set_xlabel(xlabel)
    fig.savefig(path, dpi=110)
    plt.close(fig)
