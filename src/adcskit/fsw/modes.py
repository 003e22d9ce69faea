"""Flight-software assemblies with mode logic, ready to run in the loop.

Each follows ``adcskit.Controller`` (``adcskit/controller.py``: ``init()``,
``step(state, readings, refs) -> (state, commands)``, ``estimates(state)``) and declares the
on-board references it reads in ``ephemeris_needs``.

- ``VectorDetermination``: magnetometer, Sun and horizon observations with their on-board
  references, weighted (Pareschi et al. 2024, Table 7: alpha_1 with three sensors, alpha_2
  when the horizon sensor has no Earth in view), solved by SVD, QUEST, q-method or TRIAD.
- ``DetumbleTrack``: the microsat mission (Pareschi et al. 2024, §10-11): normalised B-dot
  until the filtered |d(B/|B|)/dt| < 0.003 1/s (after a minimum time, so that the derivative
  filter has settled), then deploy and track LVLH with the nonlinear PD law, the attitude
  through a 2nd-order 0.5 rad/s Butterworth, the rate from the attitude matrices through a
  1st-order 1 rad/s Butterworth (eq. 39) or from a gyro, allocated to magnetorquers and wheels
  (eq. 45-48) or to magnetorquers alone. ``mode``: 0 detumble, 1 track.
- ``MagneticLQR``: Compass-1 attitude control (Gießelmann 2006, §5.2, §7.3): q_bo from
  determination in the orbit frame (or an ideal sensor), q_bo' by differentiation (§6.4),
  m = u x B - m_p with u = -K x (eq. 5.20 prints u x B/|B|; see ``control.lqr_dipole``);
  outage (eclipse, or the Sun not seen or seen inside the cone of half-angle beta about the
  payload boresight +b3, the coverage gap of the five sun heads) gives zero command
  (§7.3.10). ``mode``: 1 controlling, 2 outage.
"""

from functools import partial

import jax.numpy as jnp

from adcskit._pytree import pytree_dataclass, static
from adcskit.dynamics.quaternion import (
    attitude_matrix,
    quaternion_derivative,
    quaternion_from_matrix,
)
from adcskit.fsw import determination as det
from adcskit.fsw.control import (
    allocate_magnetorquers,
    allocate_magnetorquers_and_wheels,
    lqr_dipole,
    normalised_bdot_dipole,
    pd_tracking_torque,
)
from adcskit.fsw.filters import Butterworth, orthonormalise, rate_from_attitude_matrices
from adcskit.geometry import orbit_frame

SOLVERS = {"svd": det.svd_method, "quest": det.quest, "q-method": det.q_method,
           "quest-sum-of-weights": partial(det.quest, eigenvalue="sum-of-weights")}


def _unit(v):
    n = jnp.linalg.norm(v, axis=-1, keepdims=True)
    return v / jnp.where(n > 0, n, 1.0)


def _knowledge_attitude(readings):
    """(A_BN, valid) of an estimator's knowledge in the readings."""
    k = readings["knowledge"]
    return attitude_matrix(k["q_bn"]), k["valid"]


@pytree_dataclass
class VectorDetermination:
    """A_BN (on-board inertial frame) from [magnetometer, Sun, horizon] observations."""

    weights_all: jnp.ndarray  # (3,)
    weights_no_horizon: jnp.ndarray  # (3,)
    method: str = static("svd")

    def estimate(self, readings, refs):
        absent = (jnp.zeros(3), jnp.zeros(3), jnp.array(False))
        observations = [
            (_unit(readings["b_meas"]), refs["b_eci"], jnp.linalg.norm(readings["b_meas"]) > 0),
            (readings["sun_meas"], refs["sun_eci"], readings["sun_valid"])
            if "sun_meas" in readings else absent,
            (readings["nadir_meas"], -_unit(refs["r_eci"]), readings["nadir_valid"])
            if "nadir_meas" in readings else absent,
        ]
        b, r, valid = (jnp.stack(x) for x in zip(*observations, strict=True))
        w = jnp.where(valid[2], self.weights_all, self.weights_no_horizon) * valid
        if self.method == "triad":  # the two best-weighted valid observations, first trusted
            order = jnp.argsort(-w)
            q, ok = det.triad(b[order[:2]], r[order[:2]])
        else:
            q, ok = SOLVERS[self.method](b, r, w)
        return attitude_matrix(q), ok


@pytree_dataclass
class DetumbleTrack:
    k_w: float
    bdot_filter: Butterworth
    exit_rate_per_s: float
    min_detumble_samples: int
    exit_samples: int  # > 0: leave detumble by timer after this many samples
    determination: VectorDetermination
    attitude_filter: Butterworth
    rate_filter: Butterworth
    k1: float
    k2: float
    mean_motion_rad_s: float
    sample_time_s: float
    wheel_threshold_t: float
    inertia: jnp.ndarray  # (3, 3) tracking configuration, for the gyroscopic compensation
    wheel_axes: jnp.ndarray  # (W, 3)
    wheel_inertia: jnp.ndarray  # (W,)
    use_wheels: bool = static(True)
    rate_source: str = static("attitude")  # attitude | gyro
    initial_mode: int = static(0)
    filters: bool = static(True)
    reference_rate: str = static("mean-motion")
    gyroscopic_compensation: bool = static(False)
    ephemeris_needs = ("onboard_r_eci", "onboard_v_eci", "onboard_sun_eci", "onboard_b_eci")

    def init(self):
        z3 = jnp.zeros(3)
        eye = jnp.eye(3)
        return {"mode": jnp.full((), self.initial_mode, jnp.int64),
                "samples": jnp.zeros((), jnp.int64),
                "b_hat_prev": z3, "bdot_z": self.bdot_filter.init(z3), "bdot_norm": jnp.zeros(()),
                "att_z": self.attitude_filter.init(eye), "rate_z": self.rate_filter.init(eye),
                "A_rate_prev": eye, "A_est": eye, "w_est": z3, "tracking_samples":
                jnp.zeros((), jnp.int64)}

    def step(self, s, readings, refs):
        ts = self.sample_time_s
        b = readings["b_meas"]
        b_norm = jnp.linalg.norm(b)
        b_hat = _unit(b)
        first = s["samples"] == 0
        d = jnp.where(first, 0.0, (b_hat - s["b_hat_prev"]) / ts)
        bdot_z, d_f = self.bdot_filter.step(s["bdot_z"], d)
        d_norm = jnp.linalg.norm(d_f)
        m_bdot = normalised_bdot_dipole(d_f, b_norm, self.k_w)
        settled = s["samples"] >= self.min_detumble_samples
        done = jnp.where(self.exit_samples > 0, s["samples"] >= self.exit_samples,
                         settled & (d_norm < self.exit_rate_per_s))
        mode = jnp.where((s["mode"] == 0) & done, 1, s["mode"])
        # tracking: determination, filters (started at rest on the first estimate), PD law
        A_det, ok = (_knowledge_attitude(readings) if "knowledge" in readings  # an estimator's
                     else self.determination.estimate(readings, refs))
        start = s["tracking_samples"] == 0
        att_z = jnp.where(start, self.attitude_filter.init(A_det), s["att_z"])
        rate_z = jnp.where(start, self.rate_filter.init(A_det), s["rate_z"])
        if self.filters:
            att_z, A_f = self.attitude_filter.step(att_z, A_det)
            rate_z, A_r = self.rate_filter.step(rate_z, A_det)
            A_est, A_r = orthonormalise(A_f), orthonormalise(A_r)
        else:
            A_est = A_r = A_det
        w_att = jnp.where(start, 0.0, rate_from_attitude_matrices(s["A_rate_prev"], A_r, ts))
        w_est = readings["w_meas"] if self.rate_source == "gyro" else w_att
        if "knowledge" in readings:  # the estimate is already filtered: no Butterworth
            A_est, w_est = A_det, readings["knowledge"]["w_bn_body"]
        A_ln = orbit_frame(refs["r_eci"], refs["v_eci"], "nadir-x")
        A_bl = A_est @ A_ln.T
        if self.reference_rate == "orbit":
            r_ob = refs["r_eci"]
            rate = jnp.linalg.norm(jnp.cross(r_ob, refs["v_eci"])) / jnp.sum(r_ob**2)
        else:
            rate = self.mean_motion_rad_s
        torque, _, _ = pd_tracking_torque(A_bl, w_est, jnp.array([0.0, 0.0, 1.0]) * rate,
                                          self.k1, self.k2)
        if self.gyroscopic_compensation:
            h_w = (self.wheel_inertia * readings["wheel_speed_meas"]) @ self.wheel_axes \
                if "wheel_speed_meas" in readings else jnp.zeros(3)
            torque = torque + jnp.cross(w_est, self.inertia @ w_est + h_w)
        if self.use_wheels:
            m_track, h_dot = allocate_magnetorquers_and_wheels(torque, b, self.wheel_threshold_t)
        else:
            m_track, h_dot = allocate_magnetorquers(torque, b), jnp.zeros(len(self.wheel_axes))
        tracking = mode == 1
        track_ok = tracking & ok
        s_new = {
            "mode": mode, "samples": s["samples"] + 1, "b_hat_prev": b_hat, "bdot_z": bdot_z,
            "bdot_norm": d_norm,
            "att_z": jnp.where(tracking, att_z, s["att_z"]),
            "rate_z": jnp.where(tracking, rate_z, s["rate_z"]),
            "A_rate_prev": jnp.where(tracking, A_r, s["A_rate_prev"]),
            "A_est": jnp.where(tracking, A_est, s["A_est"]),
            "w_est": jnp.where(tracking, w_est, s["w_est"]),
            "tracking_samples": s["tracking_samples"] + tracking.astype(jnp.int64),
        }
        cmd = {"m_req": jnp.where(tracking, jnp.where(track_ok, m_track, 0.0), m_bdot),
               "wheel_torque": jnp.where(track_ok, h_dot, 0.0), "deploy": tracking}
        return s_new, cmd

    def estimates(self, s):
        return {"q_est": quaternion_from_matrix(s["A_est"]), "w_est": s["w_est"],
                "mode": s["mode"]}


@pytree_dataclass
class MagneticLQR:
    K: jnp.ndarray  # (3, 6)
    parasitic_dipole_am2: jnp.ndarray  # (3,)
    determination: VectorDetermination
    sample_time_s: float
    cos_nadir_cone: float  # Sun inside this cone about +b3: outage (cos of the half-angle)
    ideal_attitude: bool = static(False)
    outage: bool = static(True)
    ephemeris_needs = ("onboard_r_eci", "onboard_v_eci", "onboard_sun_eci", "onboard_b_eci",
                       "onboard_eclipse")

    def init(self):
        return {"mode": jnp.ones((), jnp.int64), "q_prev": jnp.array([0.0, 0, 0, 1]),
                "samples": jnp.zeros((), jnp.int64), "q_est": jnp.array([0.0, 0, 0, 1])}

    def step(self, s, readings, refs):
        A_on = orbit_frame(refs["r_eci"], refs["v_eci"])
        if self.ideal_attitude:
            A_bn, ok = attitude_matrix(readings["q_true"]), jnp.array(True)
        elif "knowledge" in readings:  # an estimator's attitude (adcskit.fsw.estimation)
            A_bn, ok = _knowledge_attitude(readings)
        else:
            A_bn, ok = self.determination.estimate(readings, refs)
        A_bo = A_bn @ A_on.T
        q_bo = quaternion_from_matrix(A_bo)
        if self.ideal_attitude or "knowledge" in readings:
            # q' = 1/2 Xi(q) w_bo from the true (or the estimated) rate
            rate = jnp.linalg.norm(jnp.cross(refs["r_eci"], refs["v_eci"])) / jnp.sum(
                refs["r_eci"] ** 2)
            w_bn = readings["w_true"] if self.ideal_attitude else \
                readings["knowledge"]["w_bn_body"]
            w_bo = w_bn - A_bo @ jnp.array([0.0, -rate, 0.0])
            q_dot = quaternion_derivative(q_bo, w_bo)
        else:  # numerical differentiation of successive estimates (§6.4)
            q_prev = s["q_prev"] * jnp.where(jnp.sum(q_bo * s["q_prev"]) < 0, -1.0, 1.0)
            q_dot = jnp.where(s["samples"] == 0, 0.0, (q_bo - q_prev) / self.sample_time_s)
        m = lqr_dipole(self.K, q_bo, q_dot, readings["b_meas"], self.parasitic_dipole_am2)
        available = ok
        if self.outage:  # no Sun seen, or seen inside the cone about +b3 (the coverage gap)
            sun_seen = readings["sun_valid"] & (readings["sun_meas"][2] < self.cos_nadir_cone)
            available = ok & (refs["eclipse"] < 0.5) & sun_seen
        mode = jnp.where(available, 1, 2)
        # after an outage the derivative restarts from the next valid estimate
        s_new = {"mode": mode, "q_prev": jnp.where(available, q_bo, s["q_prev"]),
                 "samples": jnp.where(available, s["samples"] + 1, 0), "q_est": q_bo}
        return s_new, {"m_req": jnp.where(available, m, 0.0)}

    def estimates(self, s):
        return {"q_est": s["q_est"], "mode": s["mode"]}
