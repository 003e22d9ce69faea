"""Compass-1 attitude control: the magnetic LQR (Gießelmann 2006, §5.2, §7.3).

q_bo from vector determination in the orbit frame (or an ideal sensor, or an estimator's
knowledge), q_bo' by differentiation (§6.4), m = u x B - m_p with u = -K x (eq. 5.20 prints
u x B/|B|; see ``adcskit.fsw.control.lqr_dipole``); outage (eclipse, or the Sun not seen or
seen inside the cone of half-angle beta about the payload boresight +b3, the coverage gap of
the five sun heads) gives zero command (§7.3.10). ``mode``: 1 controlling, 2 outage.
``attitude_error_deg``: the true attitude's error angle against the orbit frame it holds,
2 atan2(|q_e,1:3|, |q_e,4|) of A_BO = A_BN A_ON^T, as the pointing law logs its own.
"""

import math
from typing import ClassVar

import jax.numpy as jnp
import numpy as np

from adcskit._pytree import pytree_dataclass, static
from adcskit.component import LoopClock, Signal
from adcskit.controller import Law
from adcskit.dynamics.quaternion import (
    attitude_matrix,
    error_angle_deg,
    quaternion_derivative,
    quaternion_from_matrix,
)
from adcskit.ephemeris.epoch import dipole_b0_t, magnetic_equator_inclination, semi_major_axis_m
from adcskit.fsw.control import K_LQR_COMPASS1, K_LQR_REDUCED_YAW, lqr_dipole
from adcskit.fsw.vector_determination import (
    VectorDetermination,
    computed_weights,
    knowledge_attitude,
)
from adcskit.geometry import orbit_frame
from adcskit.scenario.laws import MAGNETIC_LQR, estimate_feeds_controller
from adcskit.synthesis.default_gains import lqr_gain_for


def default_gain(sc) -> np.ndarray:
    """fsw.lqr.gains not given: the LQR synthesised for this inertia and orbit with the
    table's weights q, k1, k2 where given (``adcskit.synthesis.default_gains.lqr_gain_for``,
    eq. 5.31-5.44)."""
    inertia = sc.spacecraft.inertia_deployed_kg_m2 or sc.spacecraft.inertia_kg_m2
    table = sc.fsw.lqr
    weights = {name: value for name, value in (
        ("q", table.weight_q), ("k1", table.weight_k1), ("k2", table.weight_k2))
        if value is not None}
    return lqr_gain_for(np.diag(np.asarray(inertia, float)), semi_major_axis_m(sc),
                        magnetic_equator_inclination(sc), dipole_b0_t(sc), **weights)


@pytree_dataclass
class MagneticLQR(Law):
    K: jnp.ndarray  # (3, 6)
    parasitic_dipole_am2: jnp.ndarray  # (3,)
    determination: VectorDetermination
    sample_time_s: float
    cos_nadir_cone: float  # Sun inside this cone about +b3: outage (cos of the half-angle)
    ideal_attitude: bool = static(False)
    outage: bool = static(True)
    rules = MAGNETIC_LQR
    ephemeris_needs = ("onboard_r_eci", "onboard_v_eci", "onboard_sun_eci", "onboard_b_eci",
                       "onboard_eclipse")
    signals: ClassVar = (
        Signal("attitude_error_deg", "deg", "three-axis error angle of the true attitude "
               "against the orbit frame, 2 atan2(|q_e,1:3|, |q_e,4|)"),)

    @classmethod
    def from_config(cls, table, clock, scenario):
        """``[fsw.lqr]``: the gain named (eq. 7.8, 7.9), given, or ``default_gain``'s."""
        K = {"compass1": K_LQR_COMPASS1, "reduced-yaw": K_LQR_REDUCED_YAW}.get(
            table.gains if isinstance(table.gains, str) else "", None)
        if table.gains is None:
            K = jnp.asarray(default_gain(scenario))
        K = jnp.asarray(table.gains if K is None else K)
        return cls(K, jnp.asarray(table.parasitic_dipole_am2),
                   VectorDetermination.from_config(scenario.fsw.determination, clock, scenario),
                   clock.fsw_period_s,
                   math.cos(math.radians(table.nadir_cone_deg or 0.0)),  # no outage: unread
                   ideal_attitude=table.attitude == "ideal", outage=table.outage)

    @classmethod
    def computed_gains(cls, scenario):
        """The synthesised gain, and the determination's weights where it determines the
        attitude itself."""
        out = {}
        if scenario.fsw.lqr.gains is None:
            out["fsw.lqr.gains"] = default_gain(scenario).tolist()
        if scenario.fsw.lqr.attitude == "determined" and not estimate_feeds_controller(scenario):
            out.update(computed_weights(scenario, LoopClock.of(scenario)))
        return out

    def init(self):
        return {"mode": jnp.ones((), jnp.int64), "q_prev": jnp.array([0.0, 0, 0, 1]),
                "samples": jnp.zeros((), jnp.int64), "q_est": jnp.array([0.0, 0, 0, 1]),
                "attitude_error_deg": jnp.zeros(())}

    def step(self, s, readings, refs):
        A_on = orbit_frame(refs["r_eci"], refs["v_eci"])
        if self.ideal_attitude:
            A_bn, ok = attitude_matrix(readings["q_true"]), jnp.array(True)
        elif "knowledge" in readings:  # an estimator's attitude (adcskit.fsw.estimation)
            A_bn, ok = knowledge_attitude(readings)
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
                 "samples": jnp.where(available, s["samples"] + 1, 0), "q_est": q_bo,
                 "attitude_error_deg": error_angle_deg(attitude_matrix(readings["q_true"]),
                                                       A_on)}
        return s_new, {"m_req": jnp.where(available, m, 0.0)}

    def estimates(self, s):
        return {"q_est": s["q_est"], "mode": s["mode"],
                "attitude_error_deg": s["attitude_error_deg"]}
