"""Orbits: two-body Kepler (closed form and the true-anomaly ODE), J2 secular drift, SGP4, SGP.

All return position and velocity in ECI (GCRS) [m, m/s] at elapsed times ``t_s`` from epoch.
"""

from dataclasses import dataclass

import erfa
import numpy as np

from adcskit.constants import J2_EARTH, MU_EARTH, OMEGA_EARTH, R_EARTH_EQUATORIAL
from adcskit.ephemeris import time as timescales
from adcskit.scenario.tle import parse_tle


@dataclass(frozen=True)
class KeplerElements:
    """Osculating elements at epoch: a [m], e, i, RAAN, argument of perigee, true anomaly [rad]."""

    a: float
    e: float
    i: float
    raan: float
    argp: float
    nu: float

    @property
    def mean_motion(self) -> float:
        """n = sqrt(mu / a^3) [rad/s]."""
        return float(np.sqrt(MU_EARTH / self.a**3))

    @property
    def period_s(self) -> float:
        return 2.0 * np.pi / self.mean_motion


def rotation_pqw_to_eci(raan, i, argp):
    """A_PN^T with A_PN = R3(argp) R1(i) R3(RAAN)  (Pareschi et al. 2024, eq. 6)."""
    cO, sO, ci, si = np.cos(raan), np.sin(raan), np.cos(i), np.sin(i)
    cw, sw = np.cos(argp), np.sin(argp)
    return np.moveaxis(
        np.array(
            [
                [cO * cw - sO * sw * ci, -cO * sw - sO * cw * ci, sO * si],
                [sO * cw + cO * sw * ci, -sO * sw + cO * cw * ci, -cO * si],
                [sw * si * np.ones_like(cO), cw * si * np.ones_like(cO), ci * np.ones_like(cO)],
            ]
        ),
        (0, 1),
        (-2, -1),
    )


def true_to_mean_anomaly(nu, e):
    E = 2.0 * np.arctan2(np.sqrt(1 - e) * np.sin(nu / 2), np.sqrt(1 + e) * np.cos(nu / 2))
    return E - e * np.sin(E)


def mean_to_true_anomaly(M, e, tol=1e-14):
    """Solve Kepler's equation M = E - e sin E by Newton iteration (vectorised), then nu(E)."""
    M = np.mod(np.asarray(M, dtype=float), 2 * np.pi)
    E = np.where(e < 0.8, M, np.pi * np.ones_like(M))
    for _ in range(50):
        dE = (E - e * np.sin(E) - M) / (1 - e * np.cos(E))
        E = E - dE
        if np.max(np.abs(dE)) < tol:
            break
    return 2.0 * np.arctan2(np.sqrt(1 + e) * np.sin(E / 2), np.sqrt(1 - e) * np.cos(E / 2))


def perifocal_state(a, e, nu):
    """r, v in the perifocal frame: r = a(1-e^2)/(1+e cos nu) (Pareschi et al. 2024, eq. 4-5)."""
    p = a * (1 - e**2)
    r = p / (1 + e * np.cos(nu))
    h = np.sqrt(MU_EARTH * p)
    zero = np.zeros_like(nu)
    r_p = np.stack([r * np.cos(nu), r * np.sin(nu), zero], -1)
    v_p = np.stack([-MU_EARTH / h * np.sin(nu), MU_EARTH / h * (e + np.cos(nu)), zero], -1)
    return r_p, v_p


def j2_secular_rates(el: KeplerElements):
    """Secular dRAAN/dt, dargp/dt, dM/dt - n [rad/s] from J2 (Vallado 2013, eq. 9-41)."""
    n, p = el.mean_motion, el.a * (1 - el.e**2)
    k = 1.5 * n * J2_EARTH * (R_EARTH_EQUATORIAL / p) ** 2
    draan = -k * np.cos(el.i)
    dargp = 0.5 * k * (4 - 5 * np.sin(el.i) ** 2)
    dM = 0.5 * k * np.sqrt(1 - el.e**2) * (2 - 3 * np.sin(el.i) ** 2)
    return draan, dargp, dM


def kepler_orbit(el: KeplerElements, t_s, j2: bool = False):
    """Closed-form two-body orbit (optionally with the J2 secular drift of RAAN, argp and M)."""
    t_s = np.asarray(t_s, dtype=float)
    draan, dargp, dM = j2_secular_rates(el) if j2 else (0.0, 0.0, 0.0)
    M = true_to_mean_anomaly(el.nu, el.e) + (el.mean_motion + dM) * t_s
    nu = mean_to_true_anomaly(M, el.e)
    r_p, v_p = perifocal_state(el.a, el.e, nu)
    R = rotation_pqw_to_eci(el.raan + draan * t_s, el.i, el.argp + dargp * t_s)
    return np.einsum("...ij,...j->...i", R, r_p), np.einsum("...ij,...j->...i", R, v_p)


def kepler_orbit_ode(el: KeplerElements, t_s, rtol=1e-12, atol=1e-12):
    """Two-body orbit from the true-anomaly ODE nu' = n (1 + e cos nu)^2 / (1 - e^2)^(3/2)
    (Pareschi et al. 2024, eq. 3-6), integrated with DOP853."""
    t_s = np.asarray(t_s, dtype=float)
    n, e = el.mean_motion, el.e
    from scipy.integrate import solve_ivp  # here: only this integrator needs scipy

    sol = solve_ivp(
        lambda t, nu: n * (1 + e * np.cos(nu)) ** 2 / (1 - e**2) ** 1.5,
        (0.0, float(t_s[-1])), [el.nu], t_eval=t_s, method="DOP853", rtol=rtol, atol=atol,
    )
    nu = sol.y[0]
    r_p, v_p = perifocal_state(el.a, e, nu)
    R = rotation_pqw_to_eci(el.raan, el.i, el.argp)
    return r_p @ R.T, v_p @ R.T


def sgp4_teme(sat, jd_utc):
    """SGP4 r, v in TEME [m, m/s] at two-part UTC Julian dates (the ``sgp4`` package)."""
    err, r, v = sat.sgp4_array(np.asarray(jd_utc[0], float), np.asarray(jd_utc[1], float))
    if np.any(err != 0):
        codes = sorted(set(int(c) for c in err[err != 0]))
        raise RuntimeError(f"SGP4 propagation failed with error codes {codes} (sgp4 package)")
    return r * 1e3, v * 1e3


# WGS-72 constants of Spacetrack Report No. 3 (Hoots & Roehrich 1980): k_e [er^1.5/min],
# k_2 = J2 / 2, J3, the Earth radius [km]
SGP_KE, SGP_K2, SGP_J3, SGP_KM_PER_ER = 0.0743669161, 5.413080e-4, -0.253881e-5, 6378.135


def sgp_teme(sat, jd_utc, max_iterations=10):
    """SGP (Hilton & Kuhlman 1966) r, v in TEME [m, m/s] at two-part UTC Julian dates, from the
    elements of a parsed TLE: Spacetrack Report No. 3 (Hoots & Roehrich 1980), §5.

    Secular drag and gravity (t in minutes from epoch, n0 the TLE mean motion):
        a = a0 (n0 / (n0 + 2 (n'/2) t + 3 (n''/6) t^2))^(2/3),  e = 1 - q0 / a,
        Omega = Omega0 + Omega' t,  omega = omega0 + omega' t,
        L = L0 + (n0 + omega' + Omega') t + (n'/2) t^2 + (n''/6) t^3,
    with a0 from a1 = (k_e / n0)^(2/3), d1 = 3/2 k2 / a1^2 (3 cos^2 i0 - 1) / (1 - e0^2)^(3/2),
    a0 = a1 (1 - d1/3 - d1^2 - 134/81 d1^3), Omega' = -3 k2 n0 cos i0 / p0^2,
    omega' = 3/2 k2 n0 (5 cos^2 i0 - 1) / p0^2. Long-period terms of J3 on
    (a_xN, a_yN) = (e cos omega, e sin omega - J3/(2 J2) sin i0 / p) and on L, Kepler's equation
    for E + omega by Newton steps, and the short-period J2 terms on r, u, Omega and i."""
    t = ((np.asarray(jd_utc[0], float) - sat.jdsatepoch)
         + (np.asarray(jd_utc[1], float) - sat.jdsatepochF)) * 1440.0
    n0, e0, i0 = sat.no_kozai, sat.ecco, sat.inclo
    ndot2, nddot6 = sat.ndot, sat.nddot  # the TLE's n'/2 [rad/min^2] and n''/6 [rad/min^3]
    k2, c4 = SGP_K2, SGP_J3 / (4 * SGP_K2)
    cos_i, sin_i = np.cos(i0), np.sin(i0)
    a1 = (SGP_KE / n0) ** (2 / 3)
    d1 = 1.5 * k2 / a1**2 * (3 * cos_i**2 - 1) / (1 - e0**2) ** 1.5
    a0 = a1 * (1 - d1 / 3 - d1**2 - 134 / 81 * d1**3)
    p0, q0 = a0 * (1 - e0**2), a0 * (1 - e0)
    node_dot = -3 * k2 * n0 * cos_i / p0**2
    argp_dot = 1.5 * k2 * n0 * (5 * cos_i**2 - 1) / p0**2
    a = a0 * (n0 / (n0 + (2 * ndot2 + 3 * nddot6 * t) * t)) ** (2 / 3)
    e = np.where(a > q0, 1 - q0 / np.maximum(a, q0), 1e-6)
    p = a * (1 - e**2)
    node = sat.nodeo + node_dot * t
    argp = sat.argpo + argp_dot * t
    mean_long = (sat.mo + sat.argpo + sat.nodeo
                 + (n0 + argp_dot + node_dot + (ndot2 + nddot6 * t) * t) * t)
    ax = e * np.cos(argp)
    ay = e * np.sin(argp) - c4 * sin_i / p
    mean_long = mean_long - 0.5 * c4 * sin_i * (3 + 5 * cos_i) / (1 + cos_i) / p * ax
    u = np.mod(mean_long - node, 2 * np.pi)
    ew = u.copy()  # E + omega
    for _ in range(max_iterations):
        step = (u - ay * np.cos(ew) + ax * np.sin(ew) - ew) / (
            1 - ax * np.cos(ew) - ay * np.sin(ew))
        ew = ew + np.clip(step, -1.0, 1.0)
        if np.all(np.abs(step) < 1e-12):
            break
    e_cos_e = ax * np.cos(ew) + ay * np.sin(ew)
    e_sin_e = ax * np.sin(ew) - ay * np.cos(ew)
    el2 = ax**2 + ay**2
    pl = a * (1 - el2)
    r = a * (1 - e_cos_e)
    r_dot = SGP_KE * np.sqrt(a) / r * e_sin_e
    r_u_dot = SGP_KE * np.sqrt(pl) / r
    tem = e_sin_e / (1 + np.sqrt(1 - el2))
    su = np.arctan2(a / r * (np.sin(ew) - ay - ax * tem), a / r * (np.cos(ew) - ax + ay * tem))
    rk = r + 0.5 * k2 * sin_i**2 / pl * np.cos(2 * su)
    uk = su - 0.25 * k2 * (7 * cos_i**2 - 1) / pl**2 * np.sin(2 * su)
    node_k = node + 1.5 * k2 * cos_i / pl**2 * np.sin(2 * su)
    incl_k = i0 + 1.5 * k2 * sin_i * cos_i / pl**2 * np.cos(2 * su)
    m_vec = np.stack([-np.sin(node_k) * np.cos(incl_k), np.cos(node_k) * np.cos(incl_k),
                      np.sin(incl_k)], -1)
    n_vec = np.stack([np.cos(node_k), np.sin(node_k), np.zeros_like(node_k)], -1)
    u_vec = m_vec * np.sin(uk)[..., None] + n_vec * np.cos(uk)[..., None]
    v_vec = m_vec * np.cos(uk)[..., None] - n_vec * np.sin(uk)[..., None]
    km = SGP_KM_PER_ER * 1e3
    return (rk[..., None] * u_vec * km,
            (r_dot[..., None] * u_vec + r_u_dot[..., None] * v_vec) * km / 60.0)


def teme_to_gcrs(r_teme, v_teme, ts: timescales.TimeScales, gcrs_to_itrs=None):
    """TEME -> ITRS by GMST82 and polar motion, then ITRS -> GCRS by the IAU 2006/2000A matrix
    (Vallado et al. 2006, 'Revisiting Spacetrack Report #3', eq. 1-2)."""
    g = timescales.gmst82(ts)
    c, s = np.cos(g), np.sin(g)
    R3 = np.zeros(g.shape + (3, 3))
    R3[..., 0, 0], R3[..., 0, 1], R3[..., 1, 0], R3[..., 1, 1], R3[..., 2, 2] = c, s, -s, c, 1.0
    W = erfa.pom00(ts.xp_rad, ts.yp_rad, np.zeros_like(g))  # polar motion, s' = 0
    r_pef = np.einsum("...ij,...j->...i", R3, r_teme)
    v_pef = np.einsum("...ij,...j->...i", R3, v_teme) - np.cross([0.0, 0.0, OMEGA_EARTH], r_pef)
    r_itrs = np.einsum("...ij,...j->...i", W, r_pef)
    v_itrs = np.einsum("...ij,...j->...i", W, v_pef)
    return itrs_to_gcrs(r_itrs, v_itrs, ts, gcrs_to_itrs)


def itrs_to_gcrs(r_itrs, v_itrs, ts: timescales.TimeScales, gcrs_to_itrs=None):
    """r_gcrs = R^T r_itrs, v_gcrs = R^T (v_itrs + w_E x r_itrs) with R = gcrs_to_itrs_matrix
    (pass R when it is at hand: it is the costly part)."""
    R = timescales.gcrs_to_itrs_matrix(ts) if gcrs_to_itrs is None else gcrs_to_itrs
    Rt = np.swapaxes(R, -1, -2)
    v_inertial = v_itrs + np.cross([0.0, 0.0, OMEGA_EARTH], r_itrs)
    return np.einsum("...ij,...j->...i", Rt, r_itrs), np.einsum("...ij,...j->...i", Rt, v_inertial)


def sgp4_orbit(line1: str, line2: str, ts: timescales.TimeScales, gcrs_to_itrs=None):
    """SGP4 from a TLE, converted to GCRS."""
    sat = parse_tle(line1, line2)
    r, v = sgp4_teme(sat, ts.jd_utc)
    return teme_to_gcrs(r, v, ts, gcrs_to_itrs)
