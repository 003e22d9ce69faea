"""The MEKF: its steady state against Farrenkopf's, its consistency over a batch (NEES in the
chi-square band), the bias within its 3 sigma, the Joseph update against the information
form, initialisation and the divergence reset."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import adcskit
from adcskit._pytree import pytree_dataclass
from adcskit.dynamics.quaternion import quaternion_from_axis_angle
from adcskit.fsw.estimation import MEKF, farrenkopf_continuous, farrenkopf_steady_state
from adcskit.results.knowledge import attitude_error_rad, nees, nees_band
from adcskit.scenario import scenario_from_dict

ARCSEC = math.radians(1 / 3600)
ARW, RRW = 0.15, 5.0  # deg/sqrt(h), deg/h/sqrt(h)
SIGMA_V, SIGMA_U = math.radians(ARW) / 60, math.radians(RRW) / 216000
ST_SIGMA = (10.0, 10.0, 70.0)  # arcsec: cross, cross, about the boresight (+z body)
DT = 0.5
N_RUNS = 20

# inertial hold in an equatorial orbit: the boresight +z (the orbit normal) never sees the
# Earth (limb at 66 deg) nor the Sun (declination < 23.5 deg); gyro and star tracker alone
SCENARIO = {
    "name": "mekf-consistency", "epoch_utc": "2024-03-20T12:00:00Z",
    "spacecraft": {"inertia_kg_m2": [0.05, 0.05, 0.01]},
    "orbit": {"model": "kepler", "semi_major_axis_km": 6878.0, "eccentricity": 0.0,
              "inclination_deg": 0.0, "raan_deg": 0.0, "arg_perigee_deg": 0.0,
              "true_anomaly_deg": 0.0},
    "environment": {"gravity_gradient": False},
    "simulation": {"step_s": DT, "duration_s": 600.0, "log_interval_s": DT},
    "fsw": {"controller": "none", "period_s": DT, "estimator": "mekf",
            "mekf": {"measurements": ["star_tracker"], "initial_attitude_sigma_deg": 0.1,
                     "initial_bias_sigma_deg_per_h": 20.0}},
    "sensors": {"gyro": {"arw_deg_per_sqrt_h": ARW, "rrw_deg_per_h_per_sqrt_h": RRW,
                         "initial_bias_deg_per_h": [5.0, -3.0, 8.0]},
                "star_tracker": {"cross_boresight_sigma_arcsec": ST_SIGMA[0],
                                 "about_boresight_sigma_arcsec": ST_SIGMA[2]}},
}


@pytest.fixture(scope="module")
def batch():
    return adcskit.run_batch(scenario_from_dict(SCENARIO), range(N_RUNS))


def steady(sigma_arcsec):
    return farrenkopf_steady_state(SIGMA_V, SIGMA_U, sigma_arcsec * ARCSEC, DT)


def test_discrete_steady_state_tends_to_farrenkopf_continuous():
    """As dt -> 0 with the density r = sigma_n^2 dt held, the discrete post-update steady
    state tends to the continuous closed form."""
    r = (10 * ARCSEC) ** 2 * 0.5
    p_theta, p_b = farrenkopf_continuous(SIGMA_V, SIGMA_U, r)
    dt = 1e-4
    s = farrenkopf_steady_state(SIGMA_V, SIGMA_U, math.sqrt(r / dt), dt)
    assert s["sigma_att_post_rad"] == pytest.approx(p_theta, rel=1e-3)
    assert s["sigma_bias_rad_s"] == pytest.approx(p_b, rel=1e-3)


def test_steady_state_sigma_matches_farrenkopf(batch):
    sigma = batch["sigma_att_deg"].values[0, -1] * 3600  # arcsec, deterministic per run
    expected = [steady(s)["sigma_att_post_rad"] / ARCSEC for s in ST_SIGMA]
    np.testing.assert_allclose(sigma, expected, rtol=1e-3)
    # the actual errors over the runs and the second half: the same standard deviation
    err = batch["att_error_est_deg"].values[:, 600:] * 3600
    np.testing.assert_allclose(err.std((0, 1)), expected, rtol=0.10)


def test_nees_inside_chi_square_band(batch):
    eps = nees(batch).mean(0)  # run-averaged NEES at each time
    lo, hi = nees_band(N_RUNS)
    inside = np.mean((eps >= lo) & (eps <= hi))
    assert inside >= 0.90, inside  # 95 % expected; samples are correlated in time
    assert lo <= eps.mean() <= hi


def test_bias_converges_within_three_sigma(batch):
    err = batch["gyro_bias_true"].values - batch["bias_est"].values
    sig = batch["sigma_bias_est"].values
    half = err.shape[1] // 2
    assert np.mean(np.abs(err[:, half:]) <= 3 * sig[:, half:]) >= 0.99
    initial = np.abs(batch["gyro_bias_true"].values[:, 0]).mean()
    assert np.abs(err[:, -1]).mean() < 0.25 * initial  # it learned the bias


def mekf(**kw):
    base = dict(sample_time_s=DT, sigma_v=SIGMA_V, sigma_u=SIGMA_U,
                P0=jnp.diag(jnp.array([1e-4] * 3 + [1e-10] * 3)),
                R_star_tracker=jnp.eye(3) * (10 * ARCSEC) ** 2, magnetometer_sigma_t=0.0,
                field_model_sigma_rad=0.0, sun_sigma_rad=math.radians(0.5),
                horizon_sigma_rad=0.0, vector_sigma_floor_rad=1e-4, reset_nis=21.1,
                reset_samples=3, measurements=("star_tracker",))
    base.update(kw)
    return MEKF(**base)


def test_joseph_update_equals_information_form():
    """Second implementation: P+ = (P^-1 + H^T R^-1 H)^-1 for a unit-vector update."""
    f = mekf()
    rng = np.random.default_rng(3)
    L = rng.normal(size=(6, 6)) * 1e-3
    P = jnp.asarray(L @ L.T + 1e-8 * np.eye(6))
    q = quaternion_from_axis_angle(jnp.array([1.0, 2.0, 3.0]), 0.4)
    r = jnp.array([0.6, 0.0, 0.8])
    Ar = adcskit.fsw.estimation.attitude_matrix(q) @ r
    H = jnp.concatenate([adcskit.fsw.estimation.cross_matrix(Ar), jnp.zeros((3, 3))], 1)
    R = (0.01**2) * jnp.eye(3)
    _, _, _, P_new, _, _ = f.update(q, jnp.zeros(3), jnp.zeros(0), P, jnp.zeros(3), H, R)
    info = np.linalg.inv(np.linalg.inv(P) + H.T @ np.linalg.inv(R) @ H)
    np.testing.assert_allclose(np.asarray(P_new), info, rtol=1e-6, atol=1e-18)


def test_closed_form_3x3_inverse_is_the_inverse():
    # the innovation covariance's adjugate inverse against LAPACK's, on SPD matrices whose
    # condition number reaches 1e6 (a 10 arcsec star tracker beside a 2 deg prior): the
    # relative error of an inverse is bounded by cond(S) * eps = 1e6 * 2.2e-16
    rng = np.random.default_rng(5)
    for scale in (1.0, 1e3, 1e6):
        L = rng.normal(size=(3, 3))
        S = L @ L.T + np.diag([1.0, 1.0 / scale, 1.0 / scale])
        S_inv = np.asarray(adcskit.fsw.estimation.inverse_3x3(jnp.asarray(S)))
        cond = np.linalg.cond(S)
        np.testing.assert_allclose(S_inv, np.linalg.inv(S),
                                   atol=10 * cond * 2.2e-16 * np.abs(np.linalg.inv(S)).max())


def test_initialises_from_one_frame_and_resets_on_divergence():
    f = mekf()
    step = jax.jit(f.step)
    q_true = quaternion_from_axis_angle(jnp.array([0.0, 1.0, 0.0]), 0.3)
    readings = {"w_meas": jnp.zeros(3), "b_meas": jnp.zeros(3), "st_valid": jnp.array(True),
                "st_q_meas": q_true, "st_sample": jnp.array(1)}
    s, k = step(f.init(), readings, {})
    assert bool(k["valid"]) and np.allclose(k["q_bn"], q_true)  # the tracker's quaternion
    np.testing.assert_array_equal(k["P"], f.P0)
    for n in range(2, 6):  # consistent measurements: no reset
        s, k = step(s, {**readings, "st_sample": jnp.array(n)}, {})
    assert int(s["resets"]) == 0
    # the truth jumps 5 deg (a thruster misfire the filter was not told of): the innovations
    # stay far outside their chi-square bound; after reset_samples steps it starts again
    q_jump = quaternion_from_axis_angle(jnp.array([0.0, 1.0, 0.0]), 0.3 + math.radians(5))
    for n in range(6, 6 + f.reset_samples):
        s, k = step(s, {**readings, "st_q_meas": q_jump, "st_sample": jnp.array(n)}, {})
    assert int(s["resets"]) == 1 and bool(k["valid"])
    err = attitude_error_rad(np.asarray(q_jump), np.asarray(k["q_bn"]))
    assert np.linalg.norm(err) < 1e-12  # re-initialised on the tracker's quaternion
    np.testing.assert_array_equal(k["P"], f.P0)


@pytest.mark.parametrize("w", [[0.0, 0.0, 0.0], [1e-6, -2e-6, 3e-7], [0.02, -0.05, 0.1],
                               [1.0, 2.0, -0.5]])
def test_transition_matrix_is_the_matrix_exponential(w):
    """Second implementation: expm of F dt, F = [[-[w x], -I], [0, 0]]."""
    from adcskit.dynamics.quaternion import cross_matrix
    from adcskit.fsw.estimation import transition_matrix

    w = jnp.asarray(w)
    F = jnp.block([[-cross_matrix(w), -jnp.eye(3)], [jnp.zeros((3, 6))]])
    np.testing.assert_allclose(np.asarray(transition_matrix(w, DT)),
                               np.asarray(jax.scipy.linalg.expm(F * DT)), rtol=0, atol=1e-13)


@pytree_dataclass
class TruthKnowledge:
    """An estimator that knows the truth: the knowledge interface's reference."""

    def init(self):
        return {}

    def step(self, s, readings, refs):
        return s, {"q_bn": readings["q_true"], "w_bn_body": readings["w_true"],
                   "bias": jnp.zeros(3), "P": jnp.zeros((6, 6)), "valid": jnp.array(True)}


def test_magnetic_lqr_on_perfect_knowledge_is_the_ideal_attitude_case():
    """Second implementation: the LQR fed the truth as knowledge flies exactly as with its
    own ideal attitude sensor (Giesselmann 2006, §7.3.2)."""
    import dataclasses
    import tomllib

    from adcskit.component import LoopClock
    from adcskit.components import build_law
    from adcskit.fsw.estimation import Estimated
    from adcskit.scenario import load_scenario, to_toml

    data = tomllib.loads(to_toml(load_scenario("compass1-lqr-ideal")))
    data["simulation"].pop("duration_orbits", None)
    data["simulation"]["duration_s"] = 120.0
    sc = scenario_from_dict(data)
    ideal = build_law("controller", sc, LoopClock.of(sc))
    assert ideal.ideal_attitude
    fed = Estimated(TruthKnowledge(), dataclasses.replace(ideal, ideal_attitude=False))
    a, b = adcskit.run(sc), adcskit.run(sc, controller=fed)
    assert np.array_equal(a["q_bn"].values, b["q_bn"].values)
    assert np.array_equal(a["m_cmd"].values, b["m_cmd"].values) and np.any(a["m_cmd"] != 0)


def test_unit_vector_updates_pull_the_estimate_to_the_truth():
    """Magnetometer and horizon observations (noise-free) from a start 1 deg off: the error
    falls with the covariance; with one vector only, the rotation about it stays unobserved
    (its sigma does not fall)."""
    q_true = quaternion_from_axis_angle(jnp.array([1.0, -1.0, 2.0]), 0.7)
    A = adcskit.fsw.estimation.attitude_matrix(q_true)
    b_ref, r_eci = jnp.array([0.0, 0.6, 0.8]), jnp.array([7000e3, 0.0, 0.0])
    readings = {"w_meas": jnp.zeros(3), "b_meas": A @ b_ref * 3e-5,
                "nadir_meas": A @ jnp.array([-1.0, 0.0, 0.0]), "nadir_valid": jnp.array(True)}
    refs = {"b_eci": b_ref, "r_eci": r_eci, "sun_eci": jnp.array([0.0, 0.0, 1.0])}
    off = quaternion_from_axis_angle(jnp.array([0.3, 0.5, -0.2]), math.radians(1.0))
    start = adcskit.fsw.estimation.quaternion_multiply(off, q_true)

    def run(measurements, steps=40):
        f = mekf(measurements=measurements, magnetometer_sigma_t=3e-5 * math.radians(0.1),
                 horizon_sigma_rad=math.radians(0.1))
        s = {**f.init(), "q": start, "ready": jnp.array(True)}
        step = jax.jit(f.step)
        for _ in range(steps):
            s, k = step(s, readings, refs)
        return attitude_error_rad(np.asarray(q_true), np.asarray(k["q_bn"])), np.asarray(k["P"])

    err, P = run(("magnetometer", "horizon"))
    assert np.linalg.norm(err) < 0.01 * math.radians(1.0)
    assert np.all(np.sqrt(np.diag(P)[:3]) < math.radians(0.1))
    err, P = run(("magnetometer",))
    axis = np.asarray(A @ b_ref)  # the field line in body axes
    assert abs(err @ axis) > 0.1 * math.radians(1.0)  # about the field: unobserved
    assert axis @ P[:3, :3] @ axis > 0.5 * 1e-4  # its variance stays near P0 (1e-4 rad^2)


def test_magnetometer_jacobian_is_the_finite_difference():
    """H of the magnetometer with field-error, bias and scale states (15 states) against
    central differences of y = u(b_meas(truth); m^, s^) - A(q^) (r + e^), the truth the
    estimate moved by dx along each error state (dq(dtheta) q^, b^ + db, e^ + de):
    b_meas = (1 + s) * (A (r + e) |B|) + m, across the direction (what a unit vector sees;
    along it, |r + e| = 1 to first order only). The Sun's H has no extra-state block, and the
    common scale along 1 + s^ does not turn the direction: H_s (1 + s^) = 0."""
    f = mekf(measurements=("magnetometer", "sun"), field_states=True,
             field_model_correlation_s=600.0, magnetometer_bias_states=True,
             magnetometer_scale_states=True)
    assert f.n_states == 15 and f._field == slice(0, 3)
    assert f._magnetometer_bias == slice(3, 6) and f._magnetometer_scale == slice(6, 9)
    q = quaternion_from_axis_angle(jnp.array([1.0, -2.0, 0.5]), 0.9)
    r = jnp.array([0.3, -0.5, 0.81])
    r = r / jnp.linalg.norm(r)
    e = jnp.array([2e-3, -1e-3, 3e-3, 4e-7, -2e-7, 3e-7, 0.012, -0.01, 0.004])  # field, m, s
    B = 3e-5
    est = adcskit.fsw.estimation

    def residual(dx):
        q_true = est.quaternion_multiply(est._small_rotation(dx[:3]), q)
        e_true = e + dx[6:]
        b_body = est.attitude_matrix(q_true) @ (r + e_true[:3]) * B
        b_meas = (1 + e_true[6:]) * b_body + e_true[3:6]
        u = f.corrected_magnetometer(b_meas, e)
        return u / jnp.linalg.norm(u) - est.attitude_matrix(q) @ (r + e[:3]), b_meas

    _, b_meas = residual(jnp.zeros(15))
    Ar, H = f.vector_model("magnetometer", q, e, r, b_meas)
    u = np.asarray(Ar) / np.linalg.norm(Ar)
    across = np.eye(3) - np.outer(u, u)  # A (r + e) is unit to first order only: along it, y
    np.testing.assert_allclose(across @ residual(jnp.zeros(15))[0], 0.0, atol=1e-15)
    scale = np.array([1e-6] * 6 + [1e-6] * 3 + [1e-11] * 3 + [1e-6] * 3)  # per state
    fd = np.stack([(residual(jnp.asarray(np.eye(15)[j] * h))[0]
                    - residual(jnp.asarray(-np.eye(15)[j] * h))[0]) / (2 * h)
                   for j, h in enumerate(scale)], 1)
    np.testing.assert_allclose(across @ np.asarray(H), across @ fd, atol=1e-6 * np.abs(fd).max())
    np.testing.assert_allclose(np.asarray(H[:, 12:] @ (1 + e[6:])), 0.0, atol=1e-15)
    _, H_sun = f.vector_model("sun", q, e, jnp.array([0.0, 0.0, 1.0]), b_meas)
    assert H_sun.shape == (3, 15) and np.all(np.asarray(H_sun[:, 6:]) == 0.0)
