"""Numerics and resources of a scenario, checked when it loads, before any work starts.

- Rotation per step: the loop integrates the attitude with classical RK4, whose error per step
  grows as (|w| h)^5 and whose stability interval on the imaginary axis, where the rotation's
  eigenvalues +-i|w|/2 lie, ends at |w| h / 2 = 2 sqrt(2). A 200 rad/s tumble at h = 0.1 s
  (20 rad per step) drifted |H| by 63 % in 600 s (issue 17). The initial rate may turn the
  body by at most ``MAX_ROTATION_PER_STEP_RAD`` per integration step (the presets: 0.033 rad).
- The forward-Euler state-variable filter of B-dot goes unstable for w_c Ts > 2
  (Gießelmann 2006, eq. 5.13; pole 1 - w_c Ts).
- Ephemeris grid: the loop interpolates the ephemeris linearly, whose error on an orbit is the
  chord's sag r (n dt)^2 / 8; the orbit may turn by at most
  ``MAX_ORBIT_ANGLE_PER_EPHEMERIS_STEP_RAD`` per grid step (relative error 1.25e-5; a coarse
  grid changed a microsat result from 0.267 to 0.240 rad/s, issue 17).
- SGP4 orbits (truth and on-board): the perigee radius a (1 - e) of the TLE's mean elements
  must lie outside the Earth, and SGP4 must propagate the whole run (sampled at
  ``SGP4_CHECK_POINTS`` times; its error 6 is a decayed satellite, Vallado et al. 2006).
- Resources: the integration steps, and the memory of the ephemeris build (measured peak 853
  float64 per grid sample, IGRF degree 13) plus the logs, are estimated and refused beyond
  ``MAX_INTEGRATION_STEPS`` and half the machine's memory.
"""

import math
import os

from adcskit.scenario.common import parse_epoch
from adcskit.scenario.tle import parse_tle

MAX_ROTATION_PER_STEP_RAD = 0.2
MAX_ORBIT_ANGLE_PER_EPHEMERIS_STEP_RAD = 0.01
MAX_INTEGRATION_STEPS = 10**9  # about half an hour at 1.7 us per step
EPHEMERIS_BYTES_PER_SAMPLE = 900 * 8  # measured peak: 853 float64
LOG_BYTES_PER_SAMPLE = 3 * 100 * 8  # ~100 logged float64, held about three times over
SEGMENT_S = 600.0  # the loop's segment: the ephemeris is padded up to one more segment
SGP4_CHECK_POINTS = 200
SGP4_ERRORS = {1: "mean eccentricity out of range", 2: "negative mean motion",
               3: "perturbed eccentricity out of range", 4: "negative semi-latus rectum",
               6: "the satellite has decayed"}


def memory_limit_bytes() -> int:
    """Half of the machine's physical memory."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2
    except (ValueError, OSError, AttributeError):
        return 8 << 30


def check_budget(sc) -> None:
    """Raise ValueError (naming the field and the estimate) when ``sc`` cannot run well."""
    try:
        _check_budget(sc)
    except (OverflowError, ZeroDivisionError, FloatingPointError) as exc:
        raise ValueError(f"simulation: the run's steps and memory cannot be estimated "
                         f"({type(exc).__name__}: {exc}); expected physical magnitudes") from None


def _check_budget(sc) -> None:
    sim = sc.simulation
    period = sc.orbit.period_s
    duration = sim.duration_s if sim.duration_s is not None else sim.duration_orbits * period
    duration_key = "duration_s" if sim.duration_s is not None else "duration_orbits"
    if sim.log_interval_s > duration:
        raise ValueError(f"simulation.log_interval_s = {sim.log_interval_s:g} is longer than the "
                         f"run ({duration:g} s); expected at most simulation.{duration_key}")
    padded = duration + max(SEGMENT_S, sim.log_interval_s)
    if sc.orbit.model == "sgp4":
        check_sgp4(sc.orbit.tle_line1, sc.orbit.tle_line2, sc.epoch_utc, padded, "orbit")
    if sc.fsw.onboard.orbit == "tle":
        check_sgp4(sc.fsw.onboard.tle_line1, sc.fsw.onboard.tle_line2, sc.epoch_utc, padded,
                   "fsw.onboard")
    steps = padded / sim.step_s
    if steps > MAX_INTEGRATION_STEPS:
        raise ValueError(f"simulation.{duration_key} / step_s: {steps:.3g} integration steps; "
                         f"expected at most {MAX_INTEGRATION_STEPS:.0e}")
    need = (padded / sim.ephemeris_step_s * EPHEMERIS_BYTES_PER_SAMPLE
            + duration / sim.log_interval_s * LOG_BYTES_PER_SAMPLE)
    limit = memory_limit_bytes()
    if need > limit:
        raise ValueError(
            f"simulation: {duration_key}, ephemeris_step_s = {sim.ephemeris_step_s:g} and "
            f"log_interval_s = {sim.log_interval_s:g} need about {need / 2**30:.3g} GiB; "
            f"expected at most {limit / 2**30:.3g} GiB (half this machine's memory)")
    angle = 2 * math.pi / period * sim.ephemeris_step_s
    if angle > MAX_ORBIT_ANGLE_PER_EPHEMERIS_STEP_RAD:
        longest = MAX_ORBIT_ANGLE_PER_EPHEMERIS_STEP_RAD * period / (2 * math.pi)
        raise ValueError(
            f"simulation.ephemeris_step_s = {sim.ephemeris_step_s:g}: the orbit turns "
            f"{angle:.3g} rad per step; expected at most {longest:.3g} s for this orbit "
            f"({MAX_ORBIT_ANGLE_PER_EPHEMERIS_STEP_RAD} rad)")
    rate = math.sqrt(sum(w * w for w in sc.initial.w_bn_body_rad_s))
    if rate * sim.step_s > MAX_ROTATION_PER_STEP_RAD:
        raise ValueError(
            f"simulation.step_s = {sim.step_s:g}: the initial rate {rate:.4g} rad/s turns the "
            f"body {rate * sim.step_s:.3g} rad per step; expected step_s at most "
            f"{MAX_ROTATION_PER_STEP_RAD / rate:.3g} s ({MAX_ROTATION_PER_STEP_RAD} rad per step)")



def check_sgp4(line1: str, line2: str, epoch_utc: str, duration_s: float, key: str) -> None:
    """The TLE's perigee outside the Earth, and SGP4 propagating it over the run."""
    import datetime as dt

    import numpy as np

    sat = parse_tle(line1, line2)
    perigee_km = sat.a * (1 - sat.ecco) * sat.radiusearthkm
    if perigee_km <= sat.radiusearthkm:
        raise ValueError(f"{key}.tle_line2: perigee radius {perigee_km:.1f} km is inside the "
                         f"Earth ({sat.radiusearthkm} km); expected an orbit above it")
    j2000 = dt.datetime(2000, 1, 1, 12, tzinfo=dt.UTC)
    start_jd = 2451545.0 + (parse_epoch(epoch_utc) - j2000).total_seconds() / 86400.0
    t_days = np.linspace(0.0, duration_s, SGP4_CHECK_POINTS) / 86400.0
    offset = start_jd - sat.jdsatepoch - sat.jdsatepochF
    err, _, _ = sat.sgp4_array(np.full_like(t_days, sat.jdsatepoch),
                               sat.jdsatepochF + offset + t_days)
    if np.any(err != 0):
        k = int(np.argmax(err != 0))
        raise ValueError(f"{key}.tle_line1/2: SGP4 fails {t_days[k] * 86400:.0f} s into the run "
                         f"({SGP4_ERRORS.get(int(err[k]), f'error {int(err[k])}')}); "
                         "expected an orbit that lasts the run")
