"""The reproduction suite: each row a published number, how adcskit measures it, and the verdict.

A row passes when adcskit's value lies within the stated tolerance of the published one.
Where the document's number is not reached the row says ``differs`` and names the reason
(``docs/validation.md`` has the analysis); its ``expected`` range is what adcskit measures
today, so that a change in the physics still turns it into ``fail``. No row is tuned to pass:
the presets follow the documents, and their deviations are listed in their headers.
``adcskit validate`` prints the table; ``tests/validation/test_rows.py`` asserts it.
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


def nadir_by_orbit(name: str) -> list[np.ndarray]:
    """Nadir error of the payload boresight [deg], split by orbit (index 0 = the first)."""
    from adcskit.results.metrics import BORESIGHTS, nadir_error_deg, target_frame
    from adcskit.scenario import load_scenario
    from adcskit.sim import orbital_period_s

    sc = load_scenario(name)
    ds = run_preset(name)
    err = nadir_error_deg(ds, sc.metrics.boresight_body or BORESIGHTS[target_frame(sc)])
    orbit = (ds["time"].values // orbital_period_s(sc)).astype(int)
    return [err[orbit == k] for k in range(orbit.max() + 1)]


def settled_max(name: str, first: int = 3) -> float:
    """Max nadir error from orbit ``first`` (0-based) to the end: the settled controller."""
    return float(np.concatenate(nadir_by_orbit(name)[first:]).max())


def settled_mean(name: str, first: int = 3) -> float:
    return float(np.concatenate(nadir_by_orbit(name)[first:]).mean())


def _microsat_alpha_z_max() -> float:
    """max |alpha_z| [deg] in the second orbit (tracking settled), Pareschi Fig. 10."""
    from adcskit.results.metrics import attitude_error

    ds = run_preset("microsat-mission")
    t = ds["time"].values
    alpha = np.degrees(attitude_error(ds, "nadir-x-orbit"))
    return float(np.abs(alpha[t >= t[-1] / 2, 2]).max())


def _mode_switch_s(name: str) -> float:
    switches = summary_of(name)["mode_switch_times_s"]
    return switches[0]["time_s"] if switches else float("inf")


def _sizing(key: str) -> float:
    import math

    from adcskit.design import sizing
    from adcskit.design.magnetorquer import magnetorquer_table
    from adcskit.design.presets import PRESETS

    if key == "c-bound":
        return sizing.bdot_gain(0.052, 0.328, 4.65e-5)["c_bound"]
    if key == "k-w":
        m = PRESETS["microsat-stowed"]
        return sizing.bdot_gain(15.0, 0.06, 5e-5, m.mean_motion, math.radians(m.xi_deg),
                                8.1667)["k_w"]
    if key == "budget":
        return sizing.disturbance_budget()["total_nm"]
    return magnetorquer_table()["temperatures"]["0"]["dipole_mam2"]


def _design(key: str) -> float:
    from adcskit.design.lqr import compass1_lqr
    from adcskit.design.presets import PRESETS
    from adcskit.fsw.control import K_LQR_COMPASS1, K_LQR_REDUCED_YAW

    c = PRESETS["compass1"]
    args = (c.orbit_inertia, c.semi_major_axis_m, c.incl_mag_rad, c.b0_t)
    if key == "K":
        K = compass1_lqr(*args)["K"]
        ref = np.asarray(K_LQR_COMPASS1)
        big = np.abs(ref) > 0
        return float(np.max(np.abs(K[big] / ref[big] - 1)) * 100)
    if key == "mu-7.8":
        return float(compass1_lqr(*args)["max_multiplier_abs"])
    return float(compass1_lqr(*args, K=np.asarray(K_LQR_REDUCED_YAW))["max_multiplier_abs"])


@dataclass(frozen=True)
class Row:
    id: str
    source: str
    quantity: str
    unit: str
    published: str
    tolerance: str
    measure: Callable[[], float]
    accept: Callable[[float], bool]
    expected: tuple[float, float] | None = None  # adcskit's value today, where it differs
    reason: str = ""

    def evaluate(self) -> dict:
        value = float(self.measure())
        if self.accept(value):
            status = "pass"
        elif self.expected is not None and self.expected[0] <= value <= self.expected[1]:
            status = "differs"
        else:
            status = "fail"
        return {"id": self.id, "source": self.source, "quantity": self.quantity,
                "unit": self.unit, "published": self.published, "adcskit": value,
                "tolerance": self.tolerance, "status": status, "passed": status == "pass",
                "reason": self.reason if status != "pass" else ""}


def _within(ref: float, rel: float) -> Callable[[float], bool]:
    return lambda v: abs(v - ref) <= rel * abs(ref)


G = "Gießelmann 2006"
P = "Pareschi et al. 2024"
DIPOLE_GAP = ("the uncompensated residual dipole costs 3-4 deg more here than in the document; "
              "without it (compass1-lqr-reduced-yaw) the same loop gives 8.9 deg")

ROWS: list[Row] = [
    Row("detumble-ideal", f"{G} §7.2.3", "detumble time, |w| < 0.005 rad/s", "s", "3500",
        "±10 % (read off Fig. 7.1)",
        lambda: summary_of("compass1-detumble-ideal")["detumble_time_s"], _within(3500, 0.10)),
    Row("detumble-realistic", f"{G} §7.2.5", "detumble time, full disturbances + hardware", "s",
        "3500", "±10 %", lambda: summary_of("compass1-detumble")["detumble_time_s"],
        _within(3500, 0.10)),
    Row("detumble-worst", f"{G} §7.2.6", "detumble time, worst case (Table 7.5)", "s", "4500",
        "±10 %", lambda: summary_of("compass1-detumble-worst")["detumble_time_s"],
        _within(4500, 0.10)),
    Row("lqr-ideal", f"{G} §7.3.2", "max nadir error in orbit 3", "deg",
        "sub-degree after 2 orbits", "< 1",
        lambda: float(nadir_by_orbit("compass1-lqr-ideal")[2].max()), lambda v: v < 1.0),
    Row("lqr-disturbed", f"{G} §7.3.3", "max nadir error, orbits 4-5", "deg", "about 10",
        "±20 %", lambda: settled_max("compass1-lqr-disturbed"), _within(10, 0.20)),
    Row("lqr-reduced-yaw", f"{G} §7.3.4", "max nadir error, orbits 4-5", "deg", "about 8",
        "±20 %", lambda: settled_max("compass1-lqr-reduced-yaw"), _within(8, 0.20)),
    Row("lqr-raan214", f"{G} §7.3.5", "max nadir error, orbits 4-5", "deg", "about 6",
        "±20 %", lambda: settled_max("compass1-lqr-raan214"), _within(6, 0.20)),
    Row("lqr-cg-y-best", f"{G} §7.3.6", "CG on b2 is the best of the three placements "
        "(its orbits 4-5 max minus the better of -b1, -b3)", "deg", "best case", "< 0",
        lambda: settled_max("compass1-lqr-cg-y") - min(
            settled_max("compass1-lqr-cg-minus-x"), settled_max("compass1-lqr-cg-minus-z")),
        lambda v: v < 0),
    Row("lqr-cg-y", f"{G} §7.3.6", "max nadir error, CG (0, -5, 0) mm, orbits 2-5", "deg",
        "below 5 at all times", "< 5", lambda: settled_max("compass1-lqr-cg-y", first=1),
        lambda v: v < 5.0, expected=(8.0, 11.0),
        reason="9.4 deg in orbit 2, 5.5 in orbits 4-5: the CG ranking holds, the level does "
        "not; why is unknown"),
    Row("lqr-dipole", f"{G} §7.3.7", "max nadir error with residual dipole, orbits 4-5",
        "deg", "about 10", "±20 %", lambda: settled_max("compass1-lqr-dipole"),
        _within(10, 0.20), expected=(12.0, 16.0), reason=DIPOLE_GAP),
    Row("lqr-inverted", f"{G} §7.3.8", "inverted start: orbits 4-5 max / the non-inverted "
        "case's", "-", "consistent with Fig. 7.13 after one orbit", "within ±25 %",
        lambda: settled_max("compass1-lqr-inverted") / settled_max("compass1-lqr-dipole"),
        _within(1.0, 0.25)),
    Row("lqr-discrete", f"{G} §7.3.9", "max nadir error, 1 Hz + hardware, orbits 4-5", "deg",
        "5 to 10", "<= 10", lambda: settled_max("compass1-lqr-discrete"),
        lambda v: 5.0 <= v <= 10.0, expected=(11.0, 15.0),
        reason="the discretisation and hardware change nothing (as published), the level is "
        "that of compass1-lqr-dipole: " + DIPOLE_GAP),
    Row("lqr-outage-peak", f"{G} §7.3.10", "max nadir error with outages, orbits 2-5", "deg",
        "about 20 peak", "±25 %", lambda: settled_max("compass1-lqr-outage", first=1),
        _within(20, 0.25)),
    Row("lqr-outage-mean", f"{G} §7.3.10", "mean nadir error with outages, orbits 2-5", "deg",
        "about 12 mean", "±25 %", lambda: settled_mean("compass1-lqr-outage", first=1),
        _within(12, 0.25), expected=(6.0, 10.0),
        reason="peaks match; between outages the loop settles lower than the document's"),
    Row("passive", f"{G} §7.4", "max inertial |w| over 20 passive orbits", "rad/s",
        "< 0.005 after 20 orbits", "< 0.005",
        lambda: float(np.linalg.norm(run_preset("compass1-passive")["w_bn_body"].values,
                                     axis=1).max()), lambda v: v < 0.005),
    Row("microsat-detumble", f"{P} §11.1", "detumble end (mode switch) / half an orbit", "-",
        "less than half an orbit", "< 1",
        lambda: _mode_switch_s("microsat-mission") / (0.5 * 2 * np.pi * np.sqrt(
            6851e3**3 / 3.986004418e14)), lambda v: v < 1.0),
    Row("microsat-alpha-z", f"{P} §11.2", "max |alpha_z| in the second orbit", "deg",
        "peaks of about 0.4", "±50 %", _microsat_alpha_z_max, _within(0.4, 0.5),
        expected=(0.6, 1.2), reason="the document gives no rotor inertia: with the 40 mN m s "
        "wheel of the preset the peaks are 0.7 deg, with a 1 N m s wheel about 9 deg (the "
        "slew's momentum stays in the wheel); its noise models are not given in full"),
    Row("lqr-gain", f"{G} eq. 7.8", "largest relative difference of K_LQR", "%", "K of eq. 7.8",
        "< 0.5", lambda: _design("K"), lambda v: v < 0.5),
    Row("floquet-7.8", f"{G} §7.3.1", "max |Floquet multiplier|, q = 20000", "-", "0.0684",
        "±2 %", lambda: _design("mu-7.8"), _within(0.0684, 0.02)),
    Row("floquet-7.9", f"{G} §7.3.4", "max |Floquet multiplier|, reduced yaw", "-", "0.2892",
        "±3 %", lambda: _design("mu-7.9"), _within(0.2892, 0.03)),
    Row("bdot-gain-bound", f"{G} eq. 7.3", "B-dot gain bound C", "A m^2 s/T", "3409.4",
        "±0.1", lambda: _sizing("c-bound"), lambda v: abs(v - 3409.4) <= 0.1),
    Row("microsat-k-w", f"{P} eq. 36", "normalised B-dot gain k_w, stowed", "kg m^2/s",
        "0.0363", "±5e-5", lambda: _sizing("k-w"), lambda v: abs(v - 0.0363) <= 5e-5),
    Row("disturbance-budget", f"{G} Table 3.5", "worst-case total disturbance torque", "N m",
        "5.95e-7", "±1 %", lambda: _sizing("budget"), _within(5.95e-7, 0.01)),
    Row("magnetorquer-0c", f"{G} Table 4.3", "magnetorquer dipole at 0 C", "mA m^2", "80.62",
        "±0.01", lambda: _sizing("dipole"), lambda v: abs(v - 80.62) <= 0.01),
]


def evaluate(ids=None, progress=None) -> list[dict]:
    rows = [r for r in ROWS if ids is None or r.id in ids]
    out = []
    for k, row in enumerate(rows):
        out.append(row.evaluate())
        if progress is not None:
            progress(k + 1, len(rows), row.id)
    return out
