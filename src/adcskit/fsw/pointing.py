"""Three-axis pointing on reaction wheels: quaternion feedback, eigenaxis slews, wheel
allocation and magnetic momentum dumping.

- Control law (quaternion feedback, Wie, Weiss & Arapostathis 1989, JGCD 12(3)):
  with A_E = A_BN A_RN^T, q_E its quaternion (q_E4 >= 0, i.e. sgn(q_E4) folded in),
  w_R = A_E w_RN and w_R' = A_E w_RN' - w x w_R in body axes,

      L = -Kd (w - w_R + sat(Kd^-1 (Kp q_E,1:3 + Ki int q_E,1:3)))
          + w x (I w + h_w) + I w_R'

  For Kp = 2 wn^2 I and Kd = 2 zeta wn I a small error about a principal axis, q_E,i = theta/2,
  obeys theta'' + 2 zeta wn theta' + wn^2 theta = 0. sat() limits the rate command
  Kd^-1 Kp q_E to |.| <= w_max preserving its direction: the saturation-limited eigenaxis slew
  of Wie, Bailey & Heiberg (2002, JGCD 25(1)), whose body rate about the eigenaxis levels off
  at w_max (no limit: sat = identity, the plain PD).
- Wheel allocation (minimum norm): the wheels' torque on the body is -G tau with G = [a_1..a_N]
  (3 x N), so tau = -G^+ L, G^+ = G^T (G G^T)^-1. With N > 3 the null-space motion
  (1 - G^+ G) tau_n, tau_n = -k J (Omega - Omega_bias), leaves L untouched and pulls the speeds
  towards Omega_bias = b n / max|n_i|, n the null vector of G whose first entry is positive
  (for the pyramid (1, -1, 1, -1) / 2: speeds of +-b, no net momentum, away from zero). The
  known bearing friction is added back, tau += c sgn(Omega) + c_v Omega from the tachometer
  speeds (``adcskit.actuators.reaction_wheel``), and the vector is then scaled (direction
  kept) so that no wheel exceeds its torque limit. A wheel that fails during the run
  (``[actuators.wheels] failed`` with a time) leaves the allocation once its fault is
  reported (``wheel_fault``): the same law over the wheels left (no null-space motion with
  three), friction compensation off on the failed one.
- Momentum dumping, the cross-product law (Camillo & Markley 1980, JGCD 3(6)) on the system's
  excess momentum. External torques change only the system's momentum H = I w + h_w (body
  axes; the wheels exchange momentum with the body, never with the outside), and the
  reference motion needs H_ref = I w_R + h_target, w_R = A_E w_RN the reference rate in body
  axes. The excess

      e = H - H_ref = h_w + I (w - w_R) - h_target

  is h_w - h_target once the body tracks its reference (w = w_R); during a slew the wheels'
  transient share, -I (w - w_R) for the momentum they lend the body, cancels in it, so e is
  the momentum the wheels will hold after the slew and the coils never dump (or add) the
  slew's own momentum (the momentum to unload is the total one: Markley & Crassidis 2014,
  ch. 7, momentum management). m = k e x B / |B|^2, scaled (direction kept) to the coils'
  maximum dipole, gives the torque m x B = -k e_perp (e_perp: e across B), so with no other
  external torque and a reference of constant inertial momentum
  d|E_N|^2/dt = 2 e . (m x B) = -2 k |e_perp|^2 <= 0 (E_N = A_BN^T e): the excess falls while
  the coils dump. The torque is fed forward to the wheels (L_wheels = L - m x B), so the
  wheels absorb it. Continuous, or switched on above |e| > start and off below stop.
- Attitude knowledge is pluggable: any object with ``init()`` and
  ``step(state, readings, refs) -> (state, {"q_bn", "w_bn_body", ...})``; ``IdealKnowledge``
  passes the true attitude and rate through (an estimator such as a MEKF plugs in the same);
  ``EstimatorKnowledge`` reads the knowledge an estimator in front of the controller hands it
  (``readings["knowledge"]``, ``adcskit.fsw.estimation.Estimated``). While that knowledge is
  not valid (the filter not yet initialised) the wheels are commanded no torque.
"""

from typing import ClassVar

import jax.numpy as jnp
import numpy as np

from adcskit._linalg import mm, mv
from adcskit._pytree import pytree_dataclass, static
from adcskit.component import Signal
from adcskit.constants import RAD_S_PER_RPM
from adcskit.controller import Law
from adcskit.dynamics.quaternion import (
    attitude_matrix,
    error_angle_deg,
    quaternion_from_matrix,
)
from adcskit.fsw.guidance import Guidance
from adcskit.scenario.laws import POINTING, estimate_feeds_controller
from adcskit.synthesis.pointing_gains import modal_gains


def pointing_gains(inertia, pointing):
    """(Kp, Kd, Ki) 3x3: Kp = 2 wn^2 I, Kd = 2 zeta wn I from the modal form
    (``adcskit.synthesis.pointing_gains``), or the diagonal gains given."""
    if pointing.natural_frequency_rad_s is not None:
        kp, kd = modal_gains(inertia, pointing.natural_frequency_rad_s, pointing.damping_ratio)
    else:
        kp = np.diag(np.broadcast_to(pointing.kp_nm, 3)).astype(float)
        kd = np.diag(np.broadcast_to(pointing.kd_nm_s, 3)).astype(float)
    return kp, kd, np.diag(np.broadcast_to(pointing.ki_nm_per_s, 3)).astype(float)


def _inertia(scenario) -> np.ndarray:
    """The inertia the flight software controls (deployed where given), 3x3."""
    inertia = np.asarray(scenario.spacecraft.inertia_deployed_kg_m2
                         or scenario.spacecraft.inertia_kg_m2, float)
    return np.diag(inertia) if inertia.ndim == 1 else inertia


@pytree_dataclass
class IdealKnowledge:
    """The true attitude and rate (the ideal sensor of ``readings``)."""

    def init(self):
        return {}

    def step(self, state, readings, refs):
        return state, {"q_bn": readings["q_true"], "w_bn_body": readings["w_true"]}


@pytree_dataclass
class EstimatorKnowledge:
    """The estimate of the estimator in front of the controller (``readings["knowledge"]``:
    q_bn, w_bn_body, valid; ``adcskit.fsw.estimation``)."""

    def init(self):
        return {}

    def step(self, state, readings, refs):
        k = readings["knowledge"]
        return state, {"q_bn": k["q_bn"], "w_bn_body": k["w_bn_body"], "valid": k["valid"]}


def _scale_to_limits(x, limits):
    """x scaled by one factor (direction kept) so that |x_i| <= limits_i."""
    ratio = jnp.max(jnp.abs(x) / limits)
    return x / jnp.where(ratio > 1.0, ratio, 1.0)


def _clip_norm(x, limit):
    n = jnp.linalg.norm(x)
    return x * jnp.where(n > limit, limit / jnp.where(n > 0, n, 1.0), 1.0)


@pytree_dataclass
class WheelAllocation:
    """tau = -G^+ L + (1 - G^+ G) tau_n, scaled to the torque limits (module docstring)."""

    axes_body: jnp.ndarray  # (N, 3): rows a_i
    pseudo_inverse: jnp.ndarray  # (N, 3): G^+
    rotor_inertia_kg_m2: jnp.ndarray  # (N,)
    max_torque_nm: jnp.ndarray  # (N,)
    bias_speed_rad_s: jnp.ndarray  # (N,) Omega_bias
    null_gain_per_s: float
    coulomb_friction_nm: jnp.ndarray = 0.0  # (N,) the friction the software compensates
    viscous_friction_nm_s_per_rad: jnp.ndarray = 0.0
    null_space: bool = static(False)

    @classmethod
    def of(cls, axes, rotor_inertia, max_torque, bias_speed_rad_s=None, null_gain_per_s=0.0,
           coulomb_friction_nm=0.0, viscous_friction_nm_s_per_rad=0.0):
        axes = np.asarray(axes, float)
        null = np.linalg.svd(axes.T)[2][-1] if len(axes) > 3 else np.zeros(len(axes))
        null = null * np.sign(null[np.argmax(np.abs(null) > 1e-12)] or 1.0)  # first entry > 0
        bias = (0.0 if bias_speed_rad_s is None else bias_speed_rad_s) * null / max(
            np.abs(null).max(), 1e-300)
        return cls(jnp.asarray(axes), jnp.asarray(np.linalg.pinv(axes.T)),
                   jnp.asarray(rotor_inertia), jnp.asarray(max_torque), jnp.asarray(bias),
                   float(null_gain_per_s), jnp.asarray(coulomb_friction_nm),
                   jnp.asarray(viscous_friction_nm_s_per_rad),
                   null_space=bias_speed_rad_s is not None and len(axes) > 3)

    def momentum(self, speed):
        return mv(self.axes_body.T, self.rotor_inertia_kg_m2 * speed)

    def torques(self, torque_body, speed):
        tau = -mv(self.pseudo_inverse, torque_body)
        if self.null_space:
            tau_n = -self.null_gain_per_s * self.rotor_inertia_kg_m2 * (
                speed - self.bias_speed_rad_s)
            tau = tau + tau_n - mv(self.pseudo_inverse, mv(self.axes_body.T, tau_n))
        tau = tau + self.coulomb_friction_nm * jnp.sign(speed) \
            + self.viscous_friction_nm_s_per_rad * speed
        return _scale_to_limits(tau, self.max_torque_nm)


@pytree_dataclass
class MomentumDumping:
    """m = k (h - h_t) x B / |B|^2 within the coils' dipole limit, h the system momentum less
    the body's reference share, h_w + I (w - w_R) (module docstring)."""

    gain_per_s: float
    target_nms: jnp.ndarray  # (3,) body axes
    start_nms: float
    stop_nms: float
    max_dipole_am2: float

    def dipole(self, active, h, b_body):
        """(still active, dipole [A m^2]) for the momentum h = h_w + I (w - w_R) [N m s]."""
        excess = jnp.linalg.norm(h - self.target_nms)
        active = jnp.where(active, excess > self.stop_nms, excess > self.start_nms)
        b2 = jnp.sum(b_body**2)
        m = self.gain_per_s * jnp.cross(h - self.target_nms, b_body) / jnp.where(
            b2 > 0, b2, 1.0)
        return active, jnp.where(active & (b2 > 0), _clip_norm(m, self.max_dipole_am2), 0.0)


@pytree_dataclass
class PointingController(Law):
    """Guidance, quaternion-feedback PD (with slew limit) and wheel allocation; optional
    dumping. ``mode`` logs 3 (pointing)."""

    guidance: Guidance
    allocation: WheelAllocation
    knowledge: object  # IdealKnowledge or an estimator
    inertia: jnp.ndarray  # (3, 3)
    kp: jnp.ndarray  # (3, 3)
    kd: jnp.ndarray  # (3, 3)
    kd_inv: jnp.ndarray  # (3, 3): Kd^-1, for the rate command Kd^-1 (Kp q_e + Ki integral)
    ki: jnp.ndarray  # (3, 3)
    rate_limit_rad_s: float  # inf: no limit
    sample_time_s: float
    start_time_s: float  # time of the first call [s from the start]
    dumping: MomentumDumping | None = None
    degraded: tuple = ()  # WheelAllocation once the 1st, 2nd, ... later failure is reported
    later_failures: jnp.ndarray | None = None  # (F,) the wheels that fail later, in time order
    gyroscopic_compensation: bool = static(True)
    feed_forward: bool = static(True)

    rules = POINTING
    ephemeris_needs = ("onboard_r_eci", "onboard_v_eci", "onboard_sun_eci", "onboard_b_eci")
    signals: ClassVar = (
        Signal("pointing_error_deg", "deg", "angle between the boresight and its target"),
        Signal("attitude_error_deg", "deg", "three-axis attitude error angle 2 acos|q_E4|"),
        Signal("q_ref", "1", "reference attitude A_RN, scalar last", ("q_index",)),
        Signal("dipole_dumping", "A m^2", "momentum-dumping dipole command, body axes",
               ("axis",)),
    )

    @classmethod
    def from_config(cls, table, clock, scenario, *, guidance=None, dumping: bool | None = None,
                    knowledge=None):
        """``[fsw.pointing]`` with the wheels the flight software knows (the failed ones
        excluded from the allocation) and the coils' limit for dumping; ``guidance`` (a
        guidance table) and ``dumping`` (on/off) replace the table's (a sequence's modes),
        ``knowledge`` (an object with init/step) the scenario's: the estimate of an estimator
        that feeds the controller, else the ideal sensor."""
        p, wheels = table, scenario.actuators.wheels
        n = len(wheels.axes)
        axes = np.asarray(wheels.axes, float)
        axes = axes / np.linalg.norm(axes, axis=1, keepdims=True)
        inertia = _inertia(scenario)
        kp, kd, ki = pointing_gains(inertia, p)
        bias = None if p.null_space_speed_rpm is None else p.null_space_speed_rpm * RAD_S_PER_RPM
        axes[wheels.failed_at_start] = 0.0  # the software allocates to the working wheels only
        inertia_w, max_torque = (np.broadcast_to(v, n).astype(float)
                                 for v in (wheels.rotor_inertia_kg_m2, wheels.max_torque_nm))
        friction = [np.broadcast_to(f, n).astype(float) * p.friction_compensation
                    for f in (wheels.coulomb_friction_nm, wheels.viscous_friction_nm_s_per_rad)]
        allocation = WheelAllocation.of(axes, inertia_w, max_torque, bias,
                                        p.null_space_gain_per_s, *friction)
        times = np.asarray(wheels.failure_times_s())
        later = [int(i) for i in np.argsort(times, kind="stable") if 0 < times[i] < np.inf]
        degraded = []
        for j in range(1, len(later) + 1):  # the allocation once the first j have failed
            working = ~np.isin(np.arange(n), wheels.failed_at_start + later[:j])
            left = axes * working[:, None]
            degraded.append(WheelAllocation.of(
                left, inertia_w, max_torque, bias if working.sum() > 3 else None,
                p.null_space_gain_per_s, *(f * working for f in friction)))
        d = p.dumping
        dumper = MomentumDumping(d.gain_per_s, jnp.asarray(d.target_momentum_nms), d.start_nms,
                                 d.stop_nms, scenario.actuators.magnetorquer.max_dipole_am2) \
            if (d.enabled if dumping is None else dumping) else None
        if knowledge is None:
            knowledge = (EstimatorKnowledge() if estimate_feeds_controller(scenario)
                         else IdealKnowledge())
        return cls(
            guidance=Guidance.from_config(p.guidance if guidance is None else guidance,
                                          scenario),
            allocation=allocation, degraded=tuple(degraded),
            later_failures=jnp.asarray(later, jnp.int64), knowledge=knowledge,
            inertia=jnp.asarray(inertia),
            kp=jnp.asarray(kp), kd=jnp.asarray(kd), kd_inv=jnp.asarray(np.linalg.inv(kd)),
            ki=jnp.asarray(ki), rate_limit_rad_s=p.rate_limit_rad_s or float("inf"),
            sample_time_s=clock.fsw_period_s,
            start_time_s=clock.fsw_phase_steps * clock.step_s, dumping=dumper,
            gyroscopic_compensation=p.gyroscopic_compensation, feed_forward=p.feed_forward)

    @classmethod
    def computed_gains(cls, scenario):
        """Kp and Kd (3x3) where ``[fsw.pointing]`` gives the modal form."""
        p = scenario.fsw.pointing
        if p.natural_frequency_rad_s is None:
            return {}
        kp, kd, _ = pointing_gains(_inertia(scenario), p)
        return {"fsw.pointing.kp_nm": kp.tolist(), "fsw.pointing.kd_nm_s": kd.tolist()}

    def init(self):
        z = jnp.zeros(3)
        return {"t": jnp.asarray(self.start_time_s, float), "integral": z,
                "dumping": jnp.zeros((), bool), "knowledge": self.knowledge.init(),
                "pointing_error_deg": jnp.zeros(()), "attitude_error_deg": jnp.zeros(()),
                "q_ref": jnp.array([0.0, 0.0, 0.0, 1.0]), "dipole_dumping": z,
                "mode": jnp.full((), 3, jnp.int64)}

    def control_torque(self, A_bn, w, A_rn, w_rn, w_rn_dot, h_w, integral):
        """(L body torque, q_E) of the law in the module docstring."""
        A_e = mm(A_bn, A_rn.T)
        q_e = quaternion_from_matrix(A_e)
        w_r = mv(A_e, w_rn)
        rate_cmd = mv(self.kd_inv, mv(self.kp, q_e[:3]) + mv(self.ki, integral))
        L = -mv(self.kd, w - w_r + _clip_norm(rate_cmd, self.rate_limit_rad_s))
        if self.gyroscopic_compensation:
            L = L + jnp.cross(w, mv(self.inertia, w) + h_w)
        if self.feed_forward:
            L = L + mv(self.inertia, mv(A_e, w_rn_dot) - jnp.cross(w, w_r))
        return L, q_e

    def step(self, s, readings, refs):
        t = s["t"]
        kstate, know = self.knowledge.step(s["knowledge"], readings, refs)
        A_bn = attitude_matrix(know["q_bn"])
        w = know["w_bn_body"]
        speed = readings["wheel_speed_meas"]
        h_w = self.allocation.momentum(speed)
        A_rn, w_rn, w_rn_dot = self.guidance.reference(refs, t)
        L, q_e = self.control_torque(A_bn, w, A_rn, w_rn, w_rn_dot, h_w, s["integral"])
        valid = know.get("valid", True)
        L = jnp.where(valid, L, 0.0)
        cmd = {}
        dumping, m = s["dumping"], jnp.zeros(3)
        if self.dumping is not None:
            w_r = mv(mm(A_bn, A_rn.T), w_rn)  # the reference rate, body axes
            dumping, m = self.dumping.dipole(s["dumping"], h_w + mv(self.inertia, w - w_r),
                                             readings["b_meas"])
            L = L - jnp.cross(m, readings["b_meas"])
            cmd["m_req"] = m
        cmd["wheel_torque"] = self.allocation.torques(L, speed)
        if self.degraded:  # wheels failing during the run: the allocation of those reported
            failed = jnp.sum(readings["wheel_fault"][self.later_failures])
            for j, allocation in enumerate(self.degraded, 1):
                cmd["wheel_torque"] = jnp.where(failed >= j, allocation.torques(L, speed),
                                                cmd["wheel_torque"])
        A_true = attitude_matrix(readings["q_true"])
        s_new = {"t": t + self.sample_time_s,
                 "integral": s["integral"] + jnp.where(valid, self.sample_time_s * q_e[:3],
                                                       0.0),
                 "dumping": dumping, "knowledge": kstate,
                 "pointing_error_deg": self.guidance.boresight_error_deg(A_true, refs, t),
                 "attitude_error_deg": error_angle_deg(A_true, A_rn),
                 "q_ref": quaternion_from_matrix(A_rn), "dipole_dumping": m, "mode": s["mode"]}
        return s_new, cmd

    def estimates(self, s):
        return {k: s[k] for k in ("pointing_error_deg", "attitude_error_deg", "q_ref",
                                  "dipole_dumping", "mode")}
