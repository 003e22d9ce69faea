"""The reproduction suite: each row a published number, how adcskit measures it, and the verdict.

One tolerance rule, fixed by how the document obtained its number (``docs/validation.md``):

1. a value the document computes from printed inputs (a design value, a gain, a multiplier)
   agrees to the digits it prints: within half a unit of its last printed digit (``printed``);
2. a result of the document's simulations (a figure it calls "about", "app." or "≈", a
   figure read off its plots, a simulated statistic) agrees within ±20 % (``about``);
3. an inequality or ordering the document states holds as stated (``below``, ``above``,
   ``between``).

A row passes when adcskit's value meets its tolerance. Where it does not, the row says
``differs`` and names the reason (or says plainly that the reason is unknown); its ``expected``
range is what adcskit measures today, so that a change in the physics still turns it into
``fail``. No row is tuned to pass: the presets follow the documents, and their deviations are
listed in their headers. Each row is a ``simulation`` (a preset run in the loop) or ``design``
(arithmetic or a design tool on the document's printed inputs: nothing is simulated); the
table lists them apart. ``adcskit validate`` prints it; ``tests/validation/test_rows.py``
asserts it.
"""

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np


@cache
def run_preset(name: str):
    """The run of a preset, computed once per process."""
    from adcskit import run

    return run(name)


@cache
def summary_of(name: str) -> dict:
    from adcskit.results.metrics import summary
    from adcskit.scenario import load_scenario, realise

    return summary(run_preset(name), realise(load_scenario(name)))


def _by_orbit(name: str, values: np.ndarray) -> list[np.ndarray]:
    """``values`` of the run of ``name`` split by orbit (index 0 = the first)."""
    from adcskit.scenario import load_scenario

    period = load_scenario(name).orbit.period_s
    orbit = (run_preset(name)["time"].values // period).astype(int)
    return [values[orbit == k] for k in range(orbit.max() + 1)]


def nadir_by_orbit(name: str) -> list[np.ndarray]:
    """Nadir error of the payload boresight [deg], split by orbit (index 0 = the first)."""
    from adcskit.results.metrics import BORESIGHTS, nadir_error_deg, target_frame
    from adcskit.scenario import load_scenario

    sc = load_scenario(name)
    err = nadir_error_deg(run_preset(name), sc.metrics.boresight_body
                          or BORESIGHTS[target_frame(sc)])
    return _by_orbit(name, err)


def attitude_by_orbit(name: str) -> list[np.ndarray]:
    """Three-axis attitude error [deg] (rotation angle of body from the target frame)."""
    from adcskit.results.metrics import attitude_error, target_frame
    from adcskit.scenario import load_scenario

    rotvec = attitude_error(run_preset(name), target_frame(load_scenario(name)))
    return _by_orbit(name, np.degrees(np.linalg.norm(rotvec, axis=1)))


def settled_max(name: str, first: int = 3, last: int | None = None) -> float:
    """Max nadir error of orbits ``first`` to ``last`` (0-based, default: to the end)."""
    return float(np.concatenate(nadir_by_orbit(name)[first:last]).max())


def orbits_until_within(name: str, other: str, limit_deg: float) -> float:
    """Orbits until the nadir error of ``name`` stays within ``limit_deg`` of ``other``'s
    (the two runs on the same time grid)."""
    from adcskit.scenario import load_scenario

    t = run_preset(name)["time"].values
    gap = np.abs(np.concatenate(nadir_by_orbit(name)) - np.concatenate(nadir_by_orbit(other)))
    apart = np.flatnonzero(gap > limit_deg)
    return float(t[apart[-1] + 1] / load_scenario(name).orbit.period_s) if apart.size else 0.0


def settled_mean(name: str, first: int = 3) -> float:
    return float(np.concatenate(nadir_by_orbit(name)[first:]).mean())


def orbits_to_recover(name: str, limit_deg: float) -> float:
    """Orbits until the nadir error stays below ``limit_deg`` for the rest of the run."""
    from adcskit.scenario import load_scenario

    t = run_preset(name)["time"].values
    above_limit = np.flatnonzero(np.concatenate(nadir_by_orbit(name)) >= limit_deg)
    if above_limit.size and above_limit[-1] == t.size - 1:
        return float("inf")  # not recovered within the run
    recovered = t[above_limit[-1] + 1] if above_limit.size else 0.0
    return float(recovered / load_scenario(name).orbit.period_s)


def _per_orbit_text(name: str, by_orbit=nadir_by_orbit) -> str:
    return "max per orbit " + ", ".join(f"{x.max():.2f}" for x in by_orbit(name)) + " deg"


@cache
def _microsat(preset: str = "microsat-mission") -> dict:
    """The measurable statements of Pareschi §11 (Figs. 10, 15-17) and Table 6, from the one
    run of ``preset``: its second orbit is the settled tracking (Table 6's three tracking
    orbits are replaced by it: the statistics of eq. 28 are per sample)."""
    from adcskit.calculators.sensor_accuracy import sensor_accuracy
    from adcskit.results.metrics import attitude_error
    from adcskit.scenario import load_scenario

    sc = load_scenario(preset)
    ds = run_preset(preset)
    t, mode = ds["time"].values, ds["mode"].values
    detumbling, tracking = mode == mode[0], t >= t[-1] / 2
    alpha = np.degrees(attitude_error(ds, "nadir-x-orbit"))
    active = np.abs(ds["wheel_torque"].values[~detumbling]) > 0
    limit = sc.actuators.magnetorquer.max_dipole_am2
    return {
        "alpha_z": float(np.abs(alpha[tracking, 2]).max()),
        "alpha_axes": np.abs(alpha[tracking]).max(0),
        "wheel_rpm": np.abs(ds["wheel_speed"].values).max(0) * 60 / (2 * np.pi),
        "max_rpm": sc.actuators.wheels.max_speed_rpm,
        "x_over_y": float(active[:, 0].sum() / active[:, 1].sum()),
        "coil_limit": float(np.mean(np.abs(ds["m_act"].values[detumbling]).max(1)
                                    >= 0.99 * limit)),
        "sensors": sensor_accuracy(ds.isel(time=np.flatnonzero(tracking))),
    }


def _mode_switch_s(name: str) -> float:
    switches = summary_of(name)["mode_switch_times_s"]
    return switches[0]["time_s"] if switches else float("inf")


def _sizing(key: str) -> float:
    import math

    from adcskit.calculators import sizing
    from adcskit.calculators.magnetorquer import magnetorquer_table
    from adcskit.calculators.presets import PRESETS
    from adcskit.synthesis.default_gains import bdot_bound, normalised_bdot_gain

    if key == "c-bound":
        return bdot_bound(0.052, 0.328, 4.65e-5)
    if key == "k-w":
        m = PRESETS["microsat-stowed"]
        return normalised_bdot_gain(m.mean_motion, math.radians(m.xi_deg), 8.1667)
    if key == "budget":
        return sizing.disturbance_budget(
            density_kg_m3=sizing.TABLE_3_5_DENSITY_KG_M3)["total_nm"]
    return magnetorquer_table()["temperatures"]["0"]["dipole_mam2"]


@cache
def _lqr(gains: str) -> dict:
    """compass1_lqr of the Compass-1 preset: the ARE gain, or the multipliers of ``gains``."""
    from adcskit.calculators.presets import PRESETS
    from adcskit.fsw.control import K_LQR_REDUCED_YAW
    from adcskit.synthesis.lqr import compass1_lqr

    c = PRESETS["compass1"]
    args = (c.orbit_inertia, c.semi_major_axis_m, c.incl_mag_rad, c.b0_t)
    return compass1_lqr(*args, K=np.asarray(K_LQR_REDUCED_YAW) if gains == "7.9" else None)


def _gain_in_printed_units() -> float:
    """Largest |K - K_7.8| in units of each entry's last printed digit (five significant)."""
    from adcskit.fsw.control import K_LQR_COMPASS1

    ref = np.asarray(K_LQR_COMPASS1)
    big = ref != 0
    unit = 10.0 ** (np.floor(np.log10(np.abs(ref[big]))) - 4)
    return float(np.max(np.abs(_lqr("7.8")["K"][big] - ref[big]) / unit))


def _gain_relative_pct() -> float:
    from adcskit.fsw.control import K_LQR_COMPASS1

    ref = np.asarray(K_LQR_COMPASS1)
    big = ref != 0
    return float(np.max(np.abs(_lqr("7.8")["K"][big] / ref[big] - 1)) * 100)


# Gießelmann 2006, §7.3.1 and §7.3.4: the eigenvalues of the monodromy matrix as printed
FLOQUET_PUBLISHED = {
    "7.8": [0.0549 + 0.0407j, 0.0549 - 0.0407j, 0.0148, 0.0009, 0.0, 0.0001],
    "7.9": [-0.2552 + 0.136j, -0.2552 - 0.136j, 0.0, 0.0001, 0.0002 + 0.0001j,
            0.0002 - 0.0001j],
}


def _floquet_row(gains, section, case, largest, expected, reason) -> "Row":
    """The multipliers of the gains of eq. ``gains`` against the printed set, to its digits."""
    published = ", ".join(f"{z.real:g}±{abs(z.imag):g}i" if z.imag > 0 else f"{z.real:g}"
                          for z in FLOQUET_PUBLISHED[gains] if z.imag >= 0) + f"; max {largest}"
    return Row(f"floquet-{gains}", f"{G} {section}", f"Floquet multipliers, {case} (largest "
               "distance to the printed set)", "-", published, printed("0.0001"),
               lambda: _floquet_distance(gains), kind="design", expected=expected,
               reason=reason, detail=lambda: _floquet_text(gains))


def _by_size(mu) -> np.ndarray:
    mu = np.asarray(mu, complex)
    return mu[np.lexsort((mu.imag, -np.round(np.abs(mu), 6)))]


def _floquet_distance(gains: str) -> float:
    """Largest distance between adcskit's and the printed multipliers, matched by size."""
    return float(np.max(np.abs(_by_size(_lqr(gains)["floquet_multipliers"])
                               - _by_size(FLOQUET_PUBLISHED[gains]))))


def _floquet_text(gains: str) -> str:
    mu = _by_size(_lqr(gains)["floquet_multipliers"])
    return (", ".join(f"{z.real:.4f}{z.imag:+.4f}i" if abs(z.imag) > 5e-5 else f"{z.real:.4f}"
                      for z in mu) + f"; max |mu| {np.abs(mu).max():.4f}")


@dataclass(frozen=True)
class Tolerance:
    """What a value must meet, and how the table writes it."""

    text: str
    accept: Callable[[float], bool]


def printed(value: str) -> Tolerance:
    """Rule 1: half a unit of the last digit printed in ``value`` ("3409.4": ±0.05)."""
    mantissa, _, exponent = value.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    half = 0.5 * 10.0 ** (int(exponent or 0) - decimals)
    ref = float(value)
    return Tolerance(f"±{half:g} (printed digits)", lambda v: abs(v - ref) <= half)


def about(ref: float) -> Tolerance:
    """Rule 2: ±20 % of a simulated result."""
    return Tolerance("±20 %", lambda v: abs(v - ref) <= 0.2 * abs(ref))


def below(limit: float) -> Tolerance:
    """Rule 3: the document's upper bound."""
    return Tolerance(f"< {limit:g}", lambda v: v < limit)


def above(limit: float) -> Tolerance:
    return Tolerance(f"> {limit:g}", lambda v: v > limit)


def at_least(limit: float) -> Tolerance:
    return Tolerance(f">= {limit:g}", lambda v: v >= limit)


def between(low: float, high: float) -> Tolerance:
    return Tolerance(f"{low:g} to {high:g}", lambda v: low <= v <= high)


KINDS = {"simulation": "Simulated reproductions (a preset run in the loop)",
         "model": "Design tools (a model evaluated outside the loop: field, circuit)",
         "design": "Design values (computed from the printed inputs; nothing simulated)"}


@dataclass(frozen=True)
class Row:
    id: str
    source: str
    quantity: str
    unit: str
    published: str
    tolerance: Tolerance
    measure: Callable[[], float]
    kind: str = "simulation"  # a key of KINDS
    expected: tuple[float, float] | None = None  # adcskit's value today, where it differs
    reason: str = ""
    detail: Callable[[], str] | None = None  # the rest of the quantity the document describes
    note: str = ""  # what the verdict does not say, shown whatever it is

    def evaluate(self) -> dict:
        value = float(self.measure())
        if self.tolerance.accept(value):
            status = "pass"
        elif self.expected is not None and self.expected[0] <= value <= self.expected[1]:
            status = "differs"
        else:
            status = "fail"
        return {"id": self.id, "source": self.source, "kind": self.kind,
                "quantity": self.quantity, "unit": self.unit, "published": self.published,
                "adcskit": value, "detail": self.detail() if self.detail else "",
                "tolerance": self.tolerance.text, "status": status, "passed": status == "pass",
                "reason": self.reason if status != "pass" else "", "note": self.note}


G = "Gießelmann 2006"
P = "Pareschi et al. 2024"
HALF_ORBIT_S = 0.5 * 2 * np.pi * np.sqrt(6851e3**3 / 3.986004418e14)
DIPOLE_GAP = ("bounded (validation/study_lqr_dipole.py): with the printed dipole no reading "
              "the document leaves open comes within the rule (eq. 7.8 gain 12.7, IGRF-10 "
              "14.3, QUEST on the on-board references 24.3 deg); the level follows the "
              "dipole's direction (its eight sign patterns: 11.9 to 150 deg), and compensated "
              "it is 8.9, as the text says")

MULTIPLEXING = (
    "the time-division multiplexing alone makes the difference (compass1-detumble without it: "
    "3787 s): switching the coils off for 50 ms of every 500 ms acts as a 10 % lower B-dot "
    "gain, and the detumble time is not monotonic in the gain (C = 3600, 4000, 4400 A m^2 s/T: "
    "3523, 3783, 4052 s); why the document's multiplexing delays instead is unknown")

ROWS: list[Row] = [
    # --- simulations of Gießelmann 2006 ----------------------------------------------------
    Row("detumble-ideal", f"{G} §7.2.3", "detumble time, |w| < 0.005 rad/s", "s",
        "≈ 3500", about(3500),
        lambda: summary_of("compass1-detumble-ideal")["detumble_time_s"]),
    Row("detumble-realistic", f"{G} §7.2.5", "detumble time, full disturbances + hardware", "s",
        "3500 (Fig. 7.3)", about(3500), lambda: summary_of("compass1-detumble")["detumble_time_s"],
        note="faster than detumble-ideal, against §7.2.5 (row detumble-multiplexing-delay)"),
    Row("detumble-multiplexing-delay", f"{G} §7.2.5", "realistic detumble time / the ideal's",
        "-", "multiplexing delays insignificantly", at_least(1.0),
        lambda: summary_of("compass1-detumble")["detumble_time_s"]
        / summary_of("compass1-detumble-ideal")["detumble_time_s"], expected=(0.85, 0.98),
        reason=MULTIPLEXING),
    Row("detumble-worst", f"{G} §7.2.6", "detumble time, worst case (Table 7.5)", "s",
        "4500 (Fig. 7.4)", about(4500),
        lambda: summary_of("compass1-detumble-worst")["detumble_time_s"]),
    Row("lqr-ideal", f"{G} §7.3.2", "max three-axis attitude error in orbit 3", "deg",
        "sub-degree after 2 orbits", below(1.0),
        lambda: float(attitude_by_orbit("compass1-lqr-ideal")[2].max()),
        expected=(1.5, 2.5), reason="unknown, the sweep shown (validation/"
        "study_lqr_cg_y_ideal.py): the yaw angle stays at 1.7 to 2.4 deg in orbit 3 under "
        "every reading (the rates as w_bi, IGRF-10, a 0.05 s loop), still falling; roll, "
        "pitch and the nadir error (0.89 deg) are sub-degree",
        detail=lambda: "nadir error " + _per_orbit_text("compass1-lqr-ideal") + "; three-axis "
        + _per_orbit_text("compass1-lqr-ideal", attitude_by_orbit)),
    Row("lqr-disturbed", f"{G} §7.3.3", "max nadir error, orbits 4-5", "deg", "app. 10",
        about(10), lambda: settled_max("compass1-lqr-disturbed")),
    Row("lqr-reduced-yaw", f"{G} §7.3.4", "max nadir error, orbits 4-5", "deg", "8",
        about(8), lambda: settled_max("compass1-lqr-reduced-yaw")),
    Row("lqr-raan214", f"{G} §7.3.5", "max nadir error, orbits 4-5", "deg", "about 6",
        about(6), lambda: settled_max("compass1-lqr-raan214")),
    Row("lqr-cg-y-best", f"{G} §7.3.6", "CG on b2 is the best of the three placements "
        "(its orbits 4-5 max minus the better of -b1, -b3)", "deg", "best case", below(0.0),
        lambda: settled_max("compass1-lqr-cg-y") - min(
            settled_max("compass1-lqr-cg-minus-x"), settled_max("compass1-lqr-cg-minus-z"))),
    Row("lqr-cg-y", f"{G} §7.3.6", "max nadir error, CG (0, -5, 0) mm, orbits 2-5", "deg",
        "below 5 at all times", below(5.0), lambda: settled_max("compass1-lqr-cg-y", first=1),
        expected=(8.0, 11.0), reason="unknown, the sweep shown (validation/"
        "study_lqr_cg_y_ideal.py): the CG ranking holds and orbits 4-5 stay at 5.5 deg, but "
        "orbit 2's transient reaches 9.4; no reading (the CG's sign, the rates' frame, the "
        "surface and shadow models, IGRF-10) gets orbits 2-5 below 5 (nearest 5.64)",
        detail=lambda: _per_orbit_text("compass1-lqr-cg-y")),
    Row("lqr-dipole", f"{G} §7.3.7", "max nadir error with residual dipole, orbits 4-5",
        "deg", "app. 10", about(10), lambda: settled_max("compass1-lqr-dipole"),
        expected=(12.0, 16.0), reason=DIPOLE_GAP),
    Row("lqr-inverted", f"{G} §7.3.8", "inverted start: max nadir error of orbits 3-5 (the "
        "whole orbits after 'a little more than one orbit') / the non-inverted case's", "-",
        "consistent with Fig. 7.13 after a little more than one orbit", about(1.0),
        lambda: settled_max("compass1-lqr-inverted", first=2)
        / settled_max("compass1-lqr-dipole", first=2), expected=(1.2, 1.7),
        reason="unknown, and sensitive to rounding: the recovery from the inverted start "
        "is a tumble whose per-orbit maxima move with the last bits (with fused "
        "multiply-adds 1.40, orbit 3 20.1 against 12.8 deg; without them 1.19)",
        note="at the tolerance's edge and sensitive to rounding: without fused multiply-adds "
        "(adcskit on x86-64) 1.19, with them 1.40 (differs)",
        detail=lambda: "within 2 deg of compass1-lqr-dipole from "
        f"{orbits_until_within('compass1-lqr-inverted', 'compass1-lqr-dipole', 2.0):.2f} orbits; "
        "inverted " + _per_orbit_text("compass1-lqr-inverted") + "; non-inverted "
        + _per_orbit_text("compass1-lqr-dipole")),
    Row("lqr-discrete", f"{G} §7.3.9", "max nadir error, 1 Hz + hardware, orbits 4-5", "deg",
        "5 to 10", between(5.0, 10.0), lambda: settled_max("compass1-lqr-discrete", last=5),
        expected=(11.0, 15.0),
        reason="the discretisation and hardware change nothing (as published), the level is "
        "that of compass1-lqr-dipole, whose reason is " + DIPOLE_GAP),
    Row("lqr-outage-peak", f"{G} §7.3.10", "max nadir error with outages, orbits 2-5", "deg",
        "about 20 peak", about(20), lambda: settled_max("compass1-lqr-outage", first=1),
        expected=(22.0, 27.0), reason="every peak follows an outage, as published; the "
        "outage scenario's initial condition (Table 7.9) is not printed"),
    Row("lqr-outage-mean", f"{G} §7.3.10", "mean nadir error with outages, orbits 2-5", "deg",
        "about 12 mean", about(12), lambda: settled_mean("compass1-lqr-outage", first=1),
        expected=(6.0, 10.0),
        reason="bounded (validation/study_lqr_outage.py): the mean of orbits 2-5 is set by "
        "the recovery from the unprinted start (8.4 to 35.7 deg over twelve turns about the "
        "Sun line; settled, orbits 4-5: 7.5 to 9.2 for every start), not by the outages "
        "(off: 8.7), which in nadir pointing are the eclipse alone; no start gives both "
        "about 20 peak and about 12 mean"),
    Row("passive", f"{G} §7.4", "max inertial |w| over 20 passive orbits", "rad/s",
        "< 0.005 after 20 orbits", below(0.005),
        lambda: float(np.linalg.norm(run_preset("compass1-passive")["w_bn_body"].values,
                                     axis=1).max())),
    # --- simulations of Pareschi et al. 2024 -----------------------------------------------
    Row("microsat-detumble", f"{P} §11.1", "detumble end (mode switch) / half an orbit", "-",
        "less than half an orbit", below(1.0),
        lambda: _mode_switch_s("microsat-mission") / HALF_ORBIT_S),
    Row("microsat-alpha-z", f"{P} §11.2", "max |alpha_z| in the second orbit", "deg",
        "peaks of 0.4", about(0.4), lambda: _microsat()["alpha_z"],
        expected=(0.55, 0.9), reason="bounded (validation/study_microsat_noise.py): every "
        "noise reading gives 0.72 to 0.80 deg; without sensor noise the loop peaks at 0.39 "
        "deg, the document's figure, so the excess is the noise's, through the rate estimate",
        detail=lambda: "max |alpha| per axis " + ", ".join(
            f"{a:.3f}" for a in _microsat()["alpha_axes"]) + " deg"),
    # --- design values computed from the documents' printed inputs (nothing simulated) ----
    Row("lqr-gain", f"{G} eq. 7.8", "largest |K - K_7.8|, in units of the entry's last "
        "printed digit", "-", "K of eq. 7.8", below(0.5), _gain_in_printed_units,
        kind="design", expected=(80.0, 160.0), reason="unknown: every entry is within 0.14 % but "
        "not within the five digits printed; the printed inputs are used (B0 = 30036.74 nT, "
        "a = 7070.8 km, i_m = 98.18 - 10.26 deg), each given to four or five digits",
        detail=lambda: f"largest relative difference {_gain_relative_pct():.3f} %"),
    _floquet_row("7.8", "§7.3.1", "q = 20000", "0.0684", (0.001, 0.005),
                 "bounded (validation/study_floquet.py): no variant of G(t), F, the "
                 "integration or the gain's frame comes within the printed digits; the "
                 "closest, B0 of IGRF-14, is 0.0020 off"),
    _floquet_row("7.9", "§7.3.4", "reduced yaw", "0.2892", (0.05, 0.12),
                 "bounded (validation/study_floquet.py), with what turns the pair found: the "
                 "yaw stiffness with eq. 2.70's printed sign (+sigma_3 w0^2) gives "
                 "-0.2534+-0.1432i, 0.0074 from the printed pair, but with that F the ARE "
                 "misses eq. 7.8 by 17 % and no single F reproduces both sets"),
    Row("bdot-gain-bound", f"{G} eq. 7.3", "B-dot gain bound C", "A m^2 s/T", "3409.4",
        printed("3409.4"), lambda: _sizing("c-bound"), kind="design"),
    Row("microsat-k-w", f"{P} eq. 36", "normalised B-dot gain k_w, stowed", "kg m^2/s",
        "0.0363", printed("0.0363"), lambda: _sizing("k-w"), kind="design"),
    Row("disturbance-budget", f"{G} Table 3.5", "worst-case total disturbance torque", "N m",
        "5.95e-7", printed("5.95e-7"), lambda: _sizing("budget"), kind="design",
        expected=(5.95e-7, 5.96e-7), reason="its printed terms with the text's "
        "4.587e-7 N m dipole torque sum to 5.953e-7; adcskit's drag term 1.3438e-7 (printed "
        "1.34e-7) carries the rest, and 5.9552e-7 rounds to 5.96e-7"),
    Row("magnetorquer-0c", f"{G} Table 4.3", "magnetorquer dipole at 0 C", "mA m^2", "80.62",
        printed("80.62"), lambda: _sizing("dipole"), kind="design"),
]

# --- rows added for issue 15: the documents' other measurable statements -------------------
ROWS += [
    Row("lqr-fast-rates", f"{G} §7.3.8", "orbits until the nadir error stays below 1 deg, "
        "from 0.01 rad/s body rates, ideal conditions", "-", "app. 7", about(7.0),
        lambda: orbits_to_recover("compass1-lqr-fast-rates", 1.0), expected=(1.8, 3.0),
        reason="bounded (validation/study_lqr_fast_rates.py): with the lost component at "
        "the limit (+-0.01), as w_bo or w_bi, every vector recovers below 1 deg in 1.8 to 3.6 "
        "orbits (below 10 deg in 0.8 to 3.2); only (0, 0.01, -0.01) as w_bi, a lost zero "
        "that 'limit body rates' does not suggest, comes within the rule (6.2 orbits)",
        detail=lambda: f"below 10 deg from {orbits_to_recover('compass1-lqr-fast-rates', 10):.2f}"
        " orbits; " + _per_orbit_text("compass1-lqr-fast-rates")),
    Row("lqr-discrete-drift", f"{G} §7.3.9", "max nadir error, 1 Hz + hardware, after the "
        "five settled orbits (orbits 6-10, the end of the run)", "deg", "increases to 15",
        about(15.0), lambda: settled_max("compass1-lqr-discrete", first=5),
        expected=(18.0, 27.0), reason="the thesis says the error 'increases to 15 deg' after "
        "five orbits but not over how long it looked; adcskit's keeps growing (per orbit in the "
        "detail), so the window is everything after the fifth orbit to the run's end",
        detail=lambda: _per_orbit_text("compass1-lqr-discrete")),
    Row("microsat-wheel-speed", f"{P} §11.3, Fig. 16", "max wheel speed / 6000 rpm "
        "(Table 9)", "-", "saturation much bigger than the speeds reached",
        below(0.1), lambda: float(_microsat()["wheel_rpm"].max() / _microsat()["max_rpm"]),
        detail=lambda: "max " + ", ".join(f"{w:.1f}" for w in _microsat()["wheel_rpm"])
        + " rpm (x, y)"),
    Row("microsat-x-wheel-longer", f"{P} §11.3, Fig. 15", "tracking time with the x wheel "
        "active / with the y wheel", "-", "x wheel active longer than y", above(1.0),
        lambda: _microsat()["x_over_y"]),
    Row("microsat-coils-detumble", f"{P} §11.3, Fig. 17", "fraction of the detumbling with a "
        "coil at its 15 A m^2 limit", "-", "saturate almost constantly", above(0.9),
        lambda: _microsat()["coil_limit"], expected=(0.4, 0.8),
        reason="bounded (validation/study_microsat_coils.py): over 32 draws of the document's "
        "ranges the fraction is 0 to 0.70 (median 0.35), never above 0.9; the coils saturate "
        "while the rates are high"),
]
SHARED_NOISE = "microsat-mission-shared-noise"
MAGNETOMETER_LEVEL = (
    "bounded (validation/study_microsat_noise.py): with the noise shared by the components "
    "(the reading under which the Sun and Earth rows pass) the pair passes for a sigma of "
    "4.2 to 5.9 nT, and with independent components for none; §7.2's N_p = NSD^2 at 30 Hz "
    "is 6.46 nT (+32 %, +23 %); 4.57 nT, a one-sided NSD over the Nyquist band, would pass "
    "both, but the text says N_p = NSD^2")
TABLE_6 = (  # sensor, label, (E[phi], sigma_phi) published, expected where it differs
    ("magnetometer", "magnetometer", (0.0089, 0.0078), ((0.0105, 0.0135), (0.0085, 0.011))),
    ("sun_sensor", "Sun sensor", (0.3124, 0.2720), (None, None)),
    ("earth_sensor", "Earth sensor", (1.1301, 0.8544), (None, None)),
)
for sensor, label, published, expected in TABLE_6:
    for k, (stat, key) in enumerate((("E[phi]", "mean_deg"), ("sigma_phi", "sigma_deg"))):
        ROWS.append(Row(
            f"table6-{sensor}-{key.removesuffix('_deg')}", f"{P} Table 6",
            f"{stat} of the {label}, settled tracking, noise shared by the components "
            f"({SHARED_NOISE})", "deg", f"{published[k]}", about(published[k]),
            lambda s=sensor, key=key: _microsat(SHARED_NOISE)["sensors"][s][key],
            expected=expected[k], reason=MAGNETOMETER_LEVEL))


# --- Design tools of Gießelmann ch. 3-4 (issue 15, item 6) --------------------------------
# Rows of kind "design" are arithmetic on the document's printed inputs; those of kind "model"
# evaluate a model outside the loop (the IGRF field, the coil-driver circuit model).


def _design_tool(key: str) -> float:
    if key == "field-max":
        from adcskit.calculators.field_maps import field_maps

        return field_maps(700.0, "2006-04-01", 13, 1.0)["extremes"]["total"]["max_g"]
    if key.startswith("coil-"):
        from adcskit.calculators.coil_driver import driver_comparison, driver_table

        if key == "coil-settling":
            return driver_comparison()["max_source_settling_ms"]
        return driver_table()[{"coil-m-max": "max_dipole_mam2",
                               "coil-m-res": "dipole_resolution_uam2"}[key]]
    from adcskit.calculators.magnetometer import magnetometer_performance

    return magnetometer_performance()[key]


ARITH = " (arithmetic on printed inputs)"

ROWS += [
    Row("field-max-700km", f"{G} §3.3, Fig. 3.4", "max total field, IGRF degree 13, 700 km, "
        "2006-04-01 (adcskit's IGRF-14; the thesis used IGRF-10)", "G", "0.47",
        printed("0.47"), lambda: _design_tool("field-max"), kind="model"),
    Row("coil-driver-max-dipole", f"{G} Table 4.6", "max dipole N A U_DAC / R" + ARITH,
        "mA m^2", "52.05", printed("52.05"), lambda: _design_tool("coil-m-max"), kind="design"),
    Row("coil-driver-dipole-resolution", f"{G} Table 4.6", "dipole resolution, 16-bit DAC"
        + ARITH, "uA m^2", "0.794", printed("0.794"), lambda: _design_tool("coil-m-res"),
        kind="design"),
    # No row for the settled current (Fig. 4.9's "10 mA in all cases"): the integrating
    # amplifier makes it U_in / R whatever the circuit, so agreeing tests nothing.
    Row("coil-driver-settling", f"{G} §4.1.7, Fig. 4.9", "longest 2 % settling of the "
        "current source over the same sweep (circuit model)", "ms", "app. 2", about(2.0),
        lambda: _design_tool("coil-settling"), kind="model", expected=(0.2, 0.5),
        reason="the thesis gives Fig. 4.9 as a SPICE result without its amplifier or "
        "compensation; adcskit's integrator-amplifier model with 0-4.5 V rails and an assumed "
        "1 MHz GBW settles in 0.24-0.36 ms (0.46-0.75 ms at 100 kHz; 1.2 ms for the linear loop's "
        "envelope, ln 50 / (zeta omega_n), without rails)"),
    Row("magnetometer-lsb", f"{G} §4.2.3, eq. 4.48", "ADC LSB, 2.5 V over 2^16 - 1" + ARITH,
        "uV", "38.15", printed("38.15"), lambda: _design_tool("adc_lsb_uv"), kind="design"),
    Row("magnetometer-sensitivity", f"{G} Table 4.9", "effective sensitivity A_buffer "
        "A_I-to-U / S_bias" + ARITH, "mV/G", "828", printed("828"),
        lambda: _design_tool("effective_sensitivity_mv_per_g"), kind="design"),
    Row("magnetometer-resolution", f"{G} Table 4.9", "resolution U_LSB / sensitivity" + ARITH,
        "nT", "≈5", about(5.0), lambda: _design_tool("resolution_nt"), kind="design"),
    Row("magnetometer-alpha-1", f"{G} Table 4.8, eq. 4.49", "major offset factor alpha_1"
        + ARITH, "mV/mV", "-331.2", printed("-331.2"), lambda: _design_tool("alpha_1"),
        kind="design"),
]


def evaluate(ids=None, progress=None) -> list[dict]:
    rows = [r for r in ROWS if ids is None or r.id in ids]
    out = []
    for k, row in enumerate(rows):
        out.append(row.evaluate())
        if progress is not None:
            progress(k + 1, len(rows), row.id)
    return out
