"""The Ephemeris table: truth orbit and environment on a uniform time grid, computed once by
vectorised numpy and linearly interpolated inside the attitude loop. (What a scenario's orbit
and field are at epoch, without a table: ``adcskit.ephemeris.epoch``.)"""

import math
from dataclasses import dataclass
from datetime import datetime

import jax
import jax.numpy as jnp
import numpy as np

from adcskit._pytree import pytree_dataclass
from adcskit.ephemeris import albedo, atmosphere, igrf, moon, orbit, sun
from adcskit.ephemeris import onboard as ob
from adcskit.ephemeris.epoch import scenario_inclination_deg, truth_orbit
from adcskit.ephemeris.time import gcrs_to_itrs_matrix, parse_epoch, time_scales
from adcskit.geometry import in_cylindrical_shadow, orbit_frame


@dataclass(frozen=True)
class Ephemeris:
    """Arrays on the grid ``t_s = k * step_s`` (k = 0..N-1) from ``epoch``; SI units, ECI=GCRS."""

    epoch: datetime
    step_s: float
    t_s: np.ndarray  # (N,)
    r_eci: np.ndarray  # (N, 3) m
    v_eci: np.ndarray  # (N, 3) m/s
    b_eci: np.ndarray  # (N, 3) T, geomagnetic field
    sun_eci: np.ndarray  # (N, 3) unit vector Earth -> Sun
    illumination: np.ndarray  # (N,) visible fraction of the solar disc, 0 = shadow
    density: np.ndarray  # (N,) kg/m^3
    v_rel_eci: np.ndarray  # (N, 3) m/s, velocity relative to the co-rotating atmosphere
    moon_eci: np.ndarray  # (N, 3) m, geocentric Moon position (low-precision series)
    albedo_eci: np.ndarray  # (N, 3) the sunlit Earth's irradiance vector / solar, albedo 1
    # what the flight computer knows, in its own inertial frame (see build_onboard)
    onboard_r_eci: np.ndarray  # (N, 3) m
    onboard_v_eci: np.ndarray  # (N, 3) m/s
    onboard_sun_eci: np.ndarray  # (N, 3) unit
    onboard_b_eci: np.ndarray  # (N, 3) unit field direction
    onboard_eclipse: np.ndarray  # (N,) 1 in the on-board shadow model's eclipse
    # (N, 3, 3) rad^2 ECI: the stored covariance of the map cell the on-board position lies in
    # (fsw.onboard.map_cell_error), None without one
    onboard_b_error_cov_eci: np.ndarray | None = None

    LOOP_FIELDS = ("r_eci", "v_eci", "b_eci", "sun_eci", "illumination", "density", "v_rel_eci",
                   "moon_eci", "albedo_eci", "onboard_r_eci", "onboard_v_eci", "onboard_sun_eci",
                   "onboard_b_eci", "onboard_eclipse", "onboard_b_error_cov_eci")

    def loop_arrays(self) -> dict:
        """The arrays the attitude loop interpolates (float64 numpy; ``pack`` makes them one
        JAX table), those the scenario has."""
        return {k: np.asarray(getattr(self, k), float) for k in self.LOOP_FIELDS
                if getattr(self, k) is not None}


def pack(arrays: dict) -> tuple:
    """(table (n, D), layout): the arrays side by side, so that the loop interpolates all of
    them with one gather; ``layout`` holds (key, first column, trailing shape)."""
    layout, columns, start = [], [], 0
    for key, a in arrays.items():
        a = np.asarray(a, float)
        shape = a.shape[1:]
        width = _width(shape)
        layout.append((key, start, shape))
        columns.append(a.reshape(a.shape[0], width))
        start += width
    return jax.device_put(np.concatenate(columns, axis=1)), tuple(layout)


#: XLA's CPU runtime runs a loop body's kernels one after another, without scheduling them as a
#: task graph, when no buffer they touch exceeds 512 bytes; the loop reads the ephemeris
#: through windows of at most this size (a single run takes half the time).
SMALL_BUFFER_BYTES = 512


@pytree_dataclass
class EphemerisWindow:
    """Consecutive rows ``first``, ``first + 1``, ... of a packed table, one small array per
    key: what the loop interpolates between the rows, read from the table once per block of
    steps (``window``) so that the steps' kernels touch only small buffers."""

    first: jnp.ndarray  # index of the window's first row in the table
    columns: dict  # key -> (rows, width)
    table_rows: jnp.ndarray  # the rows of the table it was taken from (of its segment's rows)


def window_rows(span_s: float, step_s: float) -> int:
    """Rows that linear interpolation reads on any [t0, t0 + span_s] from the row that holds
    t0: floor(span/step) + 3 (the interval's fractional parts can add one row), and one more
    for stage times rounded past the end."""
    return math.floor(span_s / step_s) + 4


def window_bytes(layout: tuple, span_s: float, step_s: float) -> int:
    """Size [bytes] of the widest key's window over a span: ``window_rows`` float64 rows."""
    width = max((_width(shape) for _, _, shape in layout), default=1)
    return 8 * width * window_rows(span_s, step_s)


def window(table, layout: tuple, step_s, t0, rows: int, offset=0) -> EphemerisWindow:
    """The ``rows`` rows of a packed table from the one that holds t0 [s] (the whole table
    when it is shorter); ``offset``: the table is the rows ``offset``, ``offset + 1``, ... of
    the whole one (``segment_rows``)."""
    n = table.shape[0]
    rows = min(rows, n)
    first = jnp.clip(jnp.floor(t0 / step_s).astype(jnp.int64) - offset, 0, n - rows)
    block = jax.lax.dynamic_slice_in_dim(table, first, rows, axis=0)
    return EphemerisWindow(first + offset, {key: block[:, start:start + _width(shape)]
                                            for key, start, shape in layout}, n + offset)


def segment_rows(table: np.ndarray, step_s: float, t0: float, span_s: float,
                 block_s: float) -> tuple:
    """(rows, offset): the rows of a packed table (numpy, rows on axis -2) that the windows of
    blocks of ``block_s`` read on [t0, t0 + span_s], from row ``offset``: as many whatever
    t0 (the last row repeated past the table's end, where no interpolation reads), so that
    the loop's program reads a table of one shape whatever the run's length."""
    n = window_rows(span_s + block_s, step_s) + 1
    offset = max(0, math.floor(t0 / step_s) - 1)
    rows = table[..., offset:offset + n, :]
    short = n - rows.shape[-2]
    if short > 0:
        rows = np.concatenate([rows, np.repeat(rows[..., -1:, :], short, axis=-2)], axis=-2)
    return rows, offset


def interpolate_packed(eph, layout: tuple, step_s, t) -> dict:
    """Linear interpolation at time t [s] of a packed table, or of a window of it (the same
    values, bit for bit, while t lies in the window's rows; JAX, traceable):
    v = v_k + (x - k) (v_{k+1} - v_k), x = t / step_s, k = floor(x)."""
    if not isinstance(eph, EphemerisWindow):
        eph = window(eph, layout, step_s, 0.0, eph.shape[0])
    x = t / step_s
    k = jnp.clip(jnp.floor(x).astype(jnp.int64), 0, eph.table_rows - 2)
    rows = next(iter(eph.columns.values())).shape[0]
    j = jnp.clip(k - eph.first, 0, rows - 2)
    out = {}
    for key, _, shape in layout:
        pair = jax.lax.dynamic_slice_in_dim(eph.columns[key], j, 2, axis=0)
        out[key] = (pair[0] + (x - k) * (pair[1] - pair[0])).reshape(shape)
    return out


def _width(shape) -> int:
    return int(np.prod(shape)) if shape else 1


def build_ephemeris(scenario, duration_s: float) -> Ephemeris:
    """Truth orbit and environment from epoch to ``duration_s`` (plus one grid step of margin)."""
    env, orb = scenario.environment, scenario.orbit
    step = scenario.simulation.ephemeris_step_s
    epoch = parse_epoch(scenario.epoch_utc)
    t = np.arange(int(np.ceil(duration_s / step)) + 2) * step
    ts = time_scales(epoch, t)
    R_ei = gcrs_to_itrs_matrix(ts)
    r, v = truth_orbit(orb, t, ts, R_ei)
    r_ecef = np.einsum("nij,nj->ni", R_ei, r)
    jd = ts.jd_utc[0] + ts.jd_utc[1]
    if env.magnetic_field == "igrf":
        b_ecef = igrf.igrf_ecef(r_ecef, jd, env.igrf_degree, env.igrf_model)
        b_eci = np.einsum("nji,nj->ni", R_ei, b_ecef)
    elif env.magnetic_field == "dipole":
        b_eci = np.einsum("nji,nj->ni", R_ei, igrf.centred_dipole_ecef(r_ecef, jd, env.igrf_model))
    else:
        b_eci = _orbit_dipole_eci(r, v, R_ei[0], jd[0], env.igrf_model)
    sun_pos = sun.sun_position_gcrs(ts)
    sun_hat = sun_pos / np.linalg.norm(sun_pos, axis=-1, keepdims=True)
    if env.shadow == "cylindrical":
        illumination = sun.cylindrical_illumination(r, sun_hat)
    else:
        illumination = sun.conical_illumination(r, sun_pos)
    lon, lat, h = atmosphere.geodetic(r_ecef)
    if env.atmosphere == "exponential":
        density = atmosphere.exponential_density(h, env.exponential_rho0_kg_m3,
                                                 env.exponential_h0_km * 1e3,
                                                 env.exponential_scale_height_km * 1e3)
    elif env.atmosphere == "exponential-table":
        density = atmosphere.tabulated_exponential_density(h)
    else:
        start = np.datetime64(epoch.replace(tzinfo=None), "ns")
        dates = start + (t * 1e9).astype("timedelta64[ns]")
        density = atmosphere.msis_density(dates, lon, lat, h, env.f107_sfu, env.f107a_sfu, env.ap)
    onboard = build_onboard(scenario, ts, r, v, b_eci, sun_hat, R_ei)
    return Ephemeris(
        epoch=epoch, step_s=step, t_s=t, r_eci=r, v_eci=v, b_eci=b_eci, sun_eci=sun_hat,
        illumination=illumination, density=density, v_rel_eci=atmosphere.relative_wind(r, v),
        moon_eci=moon.moon_position_gcrs(ts), albedo_eci=_albedo(scenario, t, r, sun_hat),
        **onboard,
    )


def _albedo(scenario, t, r, sun_hat) -> np.ndarray:
    """The albedo irradiance vector (``adcskit.ephemeris.albedo``) where a sun sensor sees the
    Earth's albedo, else zeros (nothing reads them)."""
    heads = scenario.sensors.sun
    if heads is None or not heads.albedo:
        return np.zeros_like(r)
    return albedo.albedo_table(t, r, sun_hat)


def build_onboard(scenario, ts, r, v, b_eci, sun_hat, R_ei) -> dict:
    """The on-board reference models along the on-board orbit (Gießelmann 2006, §6.3).

    Each piece is either the truth (GCRS) or the on-board model: the orbit from a stored TLE
    by SGP4 or SGP (left in TEME, the on-board inertial frame), the low-precision Sun (of
    date), the int16 field map looked up at the on-board Earth-fixed position (on-board GMST,
    eq. 6.43-6.44),
    the cylindrical shadow. Mixing truth and on-board pieces mixes GCRS and of-date axes
    (0.07 deg apart in 2005 by precession, 0.35 deg in 2025): that is part of what the
    on-board models cost. ``fsw.onboard.earth_rotation = "gcrs"`` looks the map up with the
    full GCRS-to-ITRS rotation ``R_ei`` instead (a flight computer with a precession-nutation
    model), so that the map's own error is all that is left. With ``map_cell_error`` the
    map's stored error covariance of the cell each on-board position lies in, rotated to ECI
    (R^T C R), is the on-board ``b_error_cov_eci``.
    """
    cfg = scenario.fsw.onboard
    if cfg.orbit != "truth":
        propagate = orbit.sgp4_teme if cfg.orbit == "tle" else orbit.sgp_teme
        r_ob, v_ob = propagate(orbit.parse_tle(cfg.tle_line1, cfg.tle_line2), ts.jd_utc)
    else:
        r_ob, v_ob = r, v
    jd_utc = ts.jd_utc[0] + ts.jd_utc[1]
    if cfg.sun == "low-precision":
        sun_ob = np.asarray(ob.low_precision_sun(jd_utc, cfg.sun_constants))
    else:
        sun_ob = sun_hat
    cell_cov = None
    if cfg.field == "map":
        fmap = ob.build_field_map(float(np.mean(np.linalg.norm(r_ob, axis=-1))), jd_utc[0],
                                  scenario_inclination_deg(scenario), cfg.map_step_deg,
                                  model=scenario.environment.igrf_model,
                                  cell_error=cfg.map_cell_error, nodes=cfg.map_nodes)
        R = (np.asarray(R_ei) if cfg.earth_rotation == "gcrs" else
             np.asarray(ob.ecef_from_eci(ob.gmst(ts.jd_ut1[0] + ts.jd_ut1[1]))))
        r_ecef = jnp.asarray(np.einsum("nij,nj->ni", R, r_ob))
        b_ob = np.einsum("nji,nj->ni", R, np.asarray(fmap.lookup(r_ecef)))
        if cfg.map_cell_error:
            cell_cov = np.einsum("nji,njk,nkl->nil", R,
                                 np.asarray(fmap.lookup_error_covariance(r_ecef)), R)
    else:
        b_ob = b_eci / np.linalg.norm(b_eci, axis=-1, keepdims=True)
    eclipse = in_cylindrical_shadow(np.asarray(r_ob, float), np.asarray(sun_ob, float))
    eclipse = eclipse.astype(float)
    return {"onboard_r_eci": r_ob, "onboard_v_eci": v_ob, "onboard_sun_eci": sun_ob,
            "onboard_b_eci": b_ob, "onboard_eclipse": eclipse,
            "onboard_b_error_cov_eci": cell_cov}


def _orbit_dipole_eci(r, v, R_ei0, jd0, model="IGRF-14"):
    """Gießelmann eq. 5.24 along the orbit, with the dipole axis frozen in ECI at epoch."""
    b0, theta_m, phi_m = (x[0] for x in igrf.dipole_parameters(jd0, model))
    # geomagnetic north pole direction (ECEF): antipode of the dipole's (theta_m, phi_m)
    pole_ecef = -np.array([np.sin(theta_m) * np.cos(phi_m), np.sin(theta_m) * np.sin(phi_m),
                           np.cos(theta_m)])
    z_m = R_ei0.T @ pole_ecef
    A_on = np.asarray(orbit_frame(r, v, "compass1"))
    h_hat = -A_on[:, 1]
    node = np.cross(z_m, h_hat)
    node /= np.linalg.norm(node, axis=-1, keepdims=True)
    r_hat = r / np.linalg.norm(r, axis=-1, keepdims=True)
    u = np.arctan2(np.sum(np.cross(node, r_hat) * h_hat, -1), np.sum(node * r_hat, -1))
    incl_m = np.arccos(np.clip(h_hat @ z_m, -1, 1))
    b_o = igrf.orbit_dipole_field(u, np.linalg.norm(r, axis=-1), incl_m, b0)
    return np.einsum("nji,nj->ni", A_on, b_o)


def onboard_field_error(scenario) -> dict:
    """The on-board field direction's error against the truth over the first orbit, as the
    ground can compute it before flight (both models are known there): e = u_onboard - u along
    the orbit at the ephemeris step. Returns {"per_axis_rad": rms |e| / sqrt(2), the RMS of
    each of its two components across the field, "covariance_rad2": mean(e e^T), its (3, 3)
    covariance on the ECI axes (an orbit's geometry makes it far from isotropic: in a polar
    orbit the field turns in the orbit plane, and so does most of its error), "correlation_s":
    the lag at which the
    autocorrelation of e, sum_t e(t) . e(t + lag) / sum_t |e(t)|^2, first falls below 1/e
    (the time constant of a first-order Gauss-Markov process with that autocorrelation),
    "rms_rad", "max_rad"}. It
    holds what the on-board pipeline costs: the map's grid and int16 storage and the
    Earth-rotation model it is looked up with (eq. 6.43-6.44 of date against GCRS)."""
    eph = build_ephemeris(scenario, scenario.orbit.period_s)
    u = eph.b_eci / np.linalg.norm(eph.b_eci, axis=-1, keepdims=True)
    u_ob = eph.onboard_b_eci / np.linalg.norm(eph.onboard_b_eci, axis=-1, keepdims=True)
    e = u_ob - u
    angle = np.arctan2(np.linalg.norm(np.cross(u_ob, u), axis=-1), np.sum(u_ob * u, -1))
    n = len(e)
    spectrum = np.fft.rfft(e, 2 * n, axis=0)
    acf = np.fft.irfft(np.abs(spectrum) ** 2, axis=0)[:n].sum(-1)
    below = np.nonzero(acf < acf[0] / math.e)[0]
    lag = below[0] if below.size else n - 1
    rms = float(np.sqrt(np.mean(angle**2)))
    return {"per_axis_rad": rms / math.sqrt(2), "covariance_rad2": e.T @ e / n,
            "correlation_s": float(lag * eph.step_s),
            "rms_rad": rms, "max_rad": float(angle.max())}
