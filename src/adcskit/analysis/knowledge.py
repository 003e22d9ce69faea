"""Attitude knowledge budget: the steady state a gyro-based filter reaches with the
scenario's sensors, from the per-axis analytic model the MEKF is checked against
(Farrenkopf 1978; Markley & Crassidis 2014, §6.4; ``adcskit.fsw.estimation``).

Each body axis is the angle-plus-bias filter with the gyro's sigma_v, sigma_u (as the MEKF
assumes them) and one attitude measurement of standard deviation sigma_n every T:

- star tracker: the axes are the principal axes of its covariance R (two across, one about
  the boresight), sigma_n their datasheet sigmas, T its sample period; the body-axis sigmas
  are those of R_s diag(p_i) R_s^T (exact while the body turns little in one period, since
  the gyro noise is isotropic);
- otherwise magnetometer and Sun sensors (sun-safe): the two directions taken orthogonal (the
  best geometry; the single-frame covariance (sum_k sigma_k^-2 (I - b_k b_k^T))^-1,
  Shuster 1981): sigma_Sun about the field line, sigma_mag about the Sun line and
  (sigma_mag^-2 + sigma_Sun^-2)^-1/2 about their normal, T the flight-software period, the
  magnetometer's angular sigma at the orbit's weakest field |B| (dipole estimate at the
  magnetic equator, B0 (R_E / a)^3 with B0 = |g10|, a from the orbital period).

Those per-axis budgets are the best geometry in steady light. Without a star tracker the
filter's sigma follows the geometry of the field and the Sun along the orbit, the eclipses
(the magnetometer alone: the rotation about the field line held by the gyro only) and the
on-board field's correlated error, none of which a per-axis steady state holds: it cannot
predict that sigma. ``covariance_along_nadir`` does: a linear covariance analysis that runs
the MEKF's own covariance recursion (``MEKF.step``, its propagation and Joseph updates, the
augmented field-error states included, with the covariance of the map cell the spacecraft is
in where the map stores it) along the nominal nadir attitude (boresight +z_b on nadir, +x_b
along the velocity) and the orbit's own field, Sun, shadow and on-board references, the
measurements noise-free. With the estimate on the nominal attitude it is the filter's
covariance; in flight it differs only by the pointing and estimation errors (which move
H = [(A r) x] by their angles) and by the measured |B| (noise / |B| of the magnetometer). It
covers the nadir mode, not detumble or sun-safe, whose attitudes are not known before the run.
"""

import math

import numpy as np

from adcskit.component import LoopClock
from adcskit.constants import MU_EARTH, R_EARTH_IGRF
from adcskit.fsw.estimation import MEKF, farrenkopf_steady_state

B0_T = 29_404.8e-9  # |g10| of IGRF-13 (2020): the axial dipole's field at the equator surface


def _budget(sigma_v, sigma_u, sigma_n, period_s):
    rows = [farrenkopf_steady_state(sigma_v, sigma_u, s, period_s) for s in sigma_n]
    return {
        "sigma_att_post_deg": [math.degrees(r["sigma_att_post_rad"]) for r in rows],
        "sigma_att_pre_deg": [math.degrees(r["sigma_att_pre_rad"]) for r in rows],
        "sigma_att_post_arcsec": [math.degrees(r["sigma_att_post_rad"]) * 3600 for r in rows],
        "sigma_bias_deg_per_h": [math.degrees(r["sigma_bias_rad_s"]) * 3600 for r in rows],
        "measurement_sigma_deg": [math.degrees(s) for s in sigma_n],
        "update_period_s": period_s,
    }


def covariance_along_nadir(sc, duration_s: float | None = None, P0=None) -> dict:
    """The MEKF's covariance along the nominal nadir attitude from epoch over ``duration_s``
    (default the scenario's), from P0 (default the filter's): {"time_s": (N,), "sigma_att_deg":
    (N, 3) body axes, "sigma_bias_deg_per_h": (N, 3), "sunlit": (N,) a sun head sees the Sun}
    at each flight-software step (module docstring)."""
    import jax
    import jax.numpy as jnp

    from adcskit.dynamics.quaternion import quaternion_from_matrix
    from adcskit.ephemeris.table import build_ephemeris
    from adcskit.scenario.loading import realise
    from adcskit.sensors.gyro import mean_rate
    from adcskit.sensors.sun_sensor import SunSensorHeads

    sc = realise(sc)
    clock = LoopClock.of(sc)
    f = MEKF.from_config(sc.fsw.mekf, clock, sc)
    if "star_tracker" in f.measurements or "horizon" in f.measurements:
        raise ValueError("covariance_along_nadir: the magnetometer and Sun sensors alone; "
                         "expected a spacecraft without a star tracker or horizon sensor")
    dt = clock.fsw_period_s
    duration = sc.duration_s if duration_s is None else duration_s
    eph = build_ephemeris(sc, duration)
    t = np.arange(int(duration / dt) + 1) * dt
    col = {k: np.stack([np.interp(t, eph.t_s, c) for c in v.reshape(len(v), -1).T], -1)
           .reshape((len(t),) + v.shape[1:]) for k, v in eph.loop_arrays().items()}
    # nadir-x-velocity: z_b = -r, y_b = -(r x v), x_b = y_b x z_b (rows of A_BN)
    z = -col["r_eci"] / np.linalg.norm(col["r_eci"], axis=-1, keepdims=True)
    h = np.cross(col["r_eci"], col["v_eci"])
    y = -h / np.linalg.norm(h, axis=-1, keepdims=True)
    A = np.stack([np.cross(y, z), y, z], 1)
    heads = (SunSensorHeads.from_config(sc.sensors.sun, clock, sc) if "sun" in f.measurements
             else None)
    key = jax.random.PRNGKey(0)
    onboard = {k.removeprefix("onboard_"): jnp.asarray(v) for k, v in col.items()
               if k.startswith("onboard_")}  # the references, as the loop hands them over
    P_start = (f.initial_covariance(f.field_covariance({k: v[0] for k, v in onboard.items()}))
               if P0 is None else jnp.asarray(P0))

    def step(P, k):
        A_k = jnp.asarray(A)[k]
        q = quaternion_from_matrix(A_k)
        w = mean_rate(jnp.asarray(A)[jnp.maximum(k - 1, 0)], A_k, dt)
        readings = {"w_meas": w, "b_meas": A_k @ jnp.asarray(col["b_eci"])[k]}
        sunlit = jnp.array(False)
        if heads is not None:
            s_meas, sunlit, _, cov = heads.reading(
                key, A_k @ jnp.asarray(col["sun_eci"])[k], jnp.asarray(col["illumination"])[k])
            readings.update({"sun_meas": s_meas, "sun_valid": sunlit, "sun_cov": cov})
        refs = {name: v[k] for name, v in onboard.items()}
        s = {**f.init(), "q": q, "P": P, "ready": jnp.array(True), "w_gyro": w}
        new, _ = f.step(s, readings, refs)
        return new["P"], (jnp.sqrt(jnp.diagonal(new["P"])[:6]), sunlit)

    _, (sig, sunlit) = jax.lax.scan(jax.jit(step), P_start, jnp.arange(len(t)))
    sig = np.asarray(sig)
    return {"time_s": t, "sigma_att_deg": np.degrees(sig[:, :3]),
            "sigma_bias_deg_per_h": np.degrees(sig[:, 3:]) * 3600, "sunlit": np.asarray(sunlit)}


def knowledge_budget(sc) -> dict:
    """{"gyro": sigma_v, sigma_u; "star_tracker": per-axis budget (if the scenario has one);
    "magnetometer_sun": per-axis budget (if it has sun sensors)}."""
    clock = LoopClock.of(sc)
    f = MEKF.from_config(sc.fsw.mekf, clock, sc)
    out = {"gyro": {"sigma_v_rad_per_sqrt_s": f.sigma_v, "sigma_u_rad_per_s_sqrt_s": f.sigma_u}}
    st = sc.sensors.star_tracker
    if st is not None:
        period = clock.steps(1 / (st.rate_hz or 1 / clock.fsw_period_s)) * clock.step_s
        variances, axes = np.linalg.eigh(np.asarray(f.R_star_tracker))
        axes[:, 0] *= np.sign(np.linalg.det(axes))  # a right-handed frame (eigh's may not be)
        budget = _budget(f.sigma_v, f.sigma_u, np.sqrt(variances), period)
        P_body = axes @ np.diag(np.radians(budget["sigma_att_post_deg"]) ** 2) @ axes.T
        out["star_tracker"] = {"tracker_axes_body": axes.T, **budget,
                               "sigma_att_body_deg": np.degrees(np.sqrt(np.diag(P_body))),
                               "sigma_att_body_arcsec": np.degrees(np.sqrt(np.diag(P_body)))
                               * 3600}
    if sc.sensors.sun is not None:
        a = (MU_EARTH * (sc.orbit.period_s / (2 * math.pi)) ** 2) ** (1 / 3)
        b_min = B0_T * (R_EARTH_IGRF / a) ** 3
        floor = f.vector_sigma_floor_rad
        s_mag = math.sqrt((f.magnetometer_sigma_t / b_min) ** 2 + f.field_model_sigma_rad**2
                          + floor**2)
        s_sun = math.hypot(f.sun_sigma_rad, floor)
        axes = [s_sun, s_mag, (s_mag**-2 + s_sun**-2) ** -0.5]
        out["magnetometer_sun"] = {"axes": ["about the field", "about the Sun line",
                                            "about their normal"],
                                   **_budget(f.sigma_v, f.sigma_u, axes, clock.fsw_period_s)}
    if st is None and sc.sensors.horizon is None and sc.sensors.sun is not None:
        lin = covariance_along_nadir(sc)
        second = lin["time_s"] >= lin["time_s"][-1] / 2  # the start's P0 forgotten
        sig, lit = lin["sigma_att_deg"][second], lin["sunlit"][second]
        out["along_nadir"] = {
            "method": "linear covariance of the MEKF along the nominal nadir attitude, "
                      "second half of the run",
            "sigma_att_sunlit_mean_deg": sig[lit].mean(0) if lit.any() else None,
            "sigma_att_eclipse_mean_deg": sig[~lit].mean(0) if (~lit).any() else None,
            "sigma_att_max_deg": sig.max(0),
            "note": "magnetometer_sun is the best geometry in steady light (Farrenkopf); "
                    "without a star tracker the filter's sigma is this one"}
    return out


CONSISTENCY_PRESETS = ("cubesat-3u", "cubesat-3u-mekf", "cubesat-3u-no-tracker")
"""The presets whose MEKF consistency per mode docs/validation.md shows."""


def consistency_study(name: str, runs: int = 20):
    """(batch Dataset, ``results.knowledge.consistency_by_mode`` of it) of ``runs`` seeds of
    the preset or scenario ``name`` (their dispersions drawn per seed)."""
    from adcskit.results.knowledge import consistency_by_mode
    from adcskit.scenario import load_scenario
    from adcskit.simulate import run_batch

    ds = run_batch(load_scenario(name), range(runs))
    return ds, consistency_by_mode(ds)
