"""From a concrete Scenario to the loop: its components, its controller and the state at t = 0.

The components come from the registry (``adcskit.components``); the mission assemblies of
``adcskit.fsw`` from ``[fsw]``. Gains that depend on the spacecraft are computed here when the
scenario leaves them to adcskit (the normalised B-dot gain from the orbit and the inertia).
"""

import dataclasses
import functools
import math

import jax
import jax.numpy as jnp
import numpy as np

from adcskit._pytree import host_array
from adcskit.component import LoopClock
from adcskit.components import build_components, command_keys
from adcskit.constants import R_EARTH_IGRF, RAD_S_PER_RPM
from adcskit.controller import controller_needs, loop_controller
from adcskit.design.default_gains import bdot_gain, lqr_gain_for
from adcskit.dynamics import euler
from adcskit.dynamics.quaternion import (
    attitude_matrix,
    quaternion_from_matrix,
    quaternion_multiply,
)
from adcskit.ephemeris.table import (
    dipole_b0_t,
    epoch_position_velocity,
    magnetic_equator_inclination,
    perigee_radius_m,
    semi_major_axis_m,
)
from adcskit.ephemeris.time import gcrs_to_itrs_matrix, time_scales
from adcskit.fsw.bdot import BDotController, StateVariableFilter
from adcskit.fsw.control import K_LQR_COMPASS1, K_LQR_REDUCED_YAW, normalised_bdot_gain
from adcskit.fsw.estimation import MEKF, Estimated
from adcskit.fsw.filters import butterworth
from adcskit.fsw.guidance import Guidance, geodetic_to_ecef, inertial_frame
from adcskit.fsw.modes import DetumbleTrack, MagneticLQR, VectorDetermination
from adcskit.fsw.pointing import (
    EstimatorKnowledge,
    IdealKnowledge,
    MomentumDumping,
    PointingController,
    WheelAllocation,
)
from adcskit.fsw.sequence import Idle, SequenceController, TransitionRule
from adcskit.geometry import orbit_frame
from adcskit.loop import LoopModel, LoopState
from adcskit.scenario import Scenario
from adcskit.scenario.common import ScenarioError, parse_epoch
from adcskit.scenario.schema import missing_required
from adcskit.sensors.magnetometer import Magnetometer
from adcskit.sensors.star_tracker import StarTracker
from adcskit.sensors.sun_sensor import SunSensorHeads


def loop_clock(sc: Scenario) -> LoopClock:
    """The integer schedule of the scenario's loop; the flight software runs at the end of the
    coils' multiplexing window. Without flight software (no fsw.period_s) the clock's period
    is one step, so that sensors without a rate_hz sample every step."""
    h = sc.simulation.step_s
    return LoopClock(h, h if sc.fsw.period_s is None else sc.fsw.period_s,
                     round(sc.actuators.magnetorquer.measurement_window_s / h))


def build_model(sc: Scenario, controller=None) -> LoopModel:
    """The loop of a concrete scenario: its registered components, the controller (the
    scenario's ``[fsw]``, or ``controller``, an ``adcskit.Controller``) and the schedule."""
    if controller is not None:
        missing = missing_required(sc, user_controller=True)
        if missing:
            raise ScenarioError(missing)
    clock = loop_clock(sc)
    parts = build_components(sc, clock)
    I_s = np.asarray(sc.inertia)
    I_d = (np.asarray(sc.spacecraft.inertia_deployed_kg_m2)
           if sc.spacecraft.inertia_deployed_kg_m2 is not None else I_s)
    inertia = np.stack([I_s, I_d])
    fsw = build_controller(sc) if controller is None else loop_controller(controller)
    if sc.fsw.estimator == "mekf":
        fsw = Estimated(build_estimator(sc, clock), fsw, sc.fsw.mekf.feeds_controller)
    deploy = sc.spacecraft.deploy_time_s
    return LoopModel(
        inertia=host_array(inertia), inertia_inv=host_array(np.linalg.inv(inertia)),
        euler_tolerance=sc.dynamics.euler_switch_tolerance, sensors=parts["sensor"],
        actuators=parts["actuator"], disturbances=parts["disturbance"], controller=fsw,
        step_s=clock.step_s, ephemeris_step_s=sc.simulation.ephemeris_step_s,
        fsw_period_steps=clock.fsw_period_steps,
        steps_per_log=clock.steps(sc.simulation.log_interval_s),
        fsw_phase_steps=clock.fsw_phase_steps,
        deploy_step=-1 if deploy is None else round(deploy / clock.step_s),
        deployable=sc.spacecraft.inertia_deployed_kg_m2 is not None,
        kinematics=sc.dynamics.kinematics, wheel_gyroscopic=sc.dynamics.wheel_gyroscopic,
        controller_needs=() if fsw is None else controller_needs(fsw),
        command_keys=command_keys(),
    )


def default_bdot_gain(sc: Scenario) -> float:
    """fsw.bdot.gain not given: the bound of Gießelmann eq. 7.3 for this spacecraft
    (``adcskit.design.default_gains.bdot_gain``)."""
    return bdot_gain(sc.actuators.magnetorquer.max_dipole_am2,
                     float(np.linalg.norm(sc.initial.w_bn_body_rad_s)),
                     2 * math.pi / sc.orbit.period_s, dipole_b0_t(sc),
                     perigee_radius_m(sc))


def default_lqr_gain(sc: Scenario) -> np.ndarray:
    """fsw.lqr.gains not given: the LQR synthesised for this inertia and orbit
    (``adcskit.design.default_gains.lqr_gain_for``)."""
    inertia = sc.spacecraft.inertia_deployed_kg_m2 or sc.spacecraft.inertia_kg_m2
    return lqr_gain_for(np.diag(np.asarray(inertia, float)), semi_major_axis_m(sc),
                        magnetic_equator_inclination(sc), dipole_b0_t(sc))


def magnetometer_sigma_t(sc: Scenario, clock: LoopClock) -> float:
    """1-sigma noise of one magnetometer axis [T]: its Gaussian sigma, or peak / sqrt(3) of
    its uniform noise."""
    mag = Magnetometer.from_config(sc.sensors.magnetometer, clock, sc)
    return {"gaussian": mag.noise_t, "uniform": mag.noise_t / math.sqrt(3)}.get(
        mag.noise_kind, 0.0)


def weakest_field_t(sc: Scenario) -> float:
    """|B| of the centred dipole over the magnetic equator at the semi-major axis,
    B0 (R_E / a)^3 (Gießelmann 2006, eq. 3.6): the orbit's weakest field."""
    return dipole_b0_t(sc) * (R_EARTH_IGRF / semi_major_axis_m(sc)) ** 3


def direction_sigmas_rad(sc: Scenario) -> np.ndarray:
    """1-sigma angular error [rad] of the magnetometer, Sun and horizon directions (inf for a
    sensor the spacecraft lacks): the magnetometer's sigma_B / |B|_min with the on-board
    field's error (fsw.mekf.field_model_sigma_deg), the Sun heads' and the horizon sensor's
    accuracy, each with the least sigma fsw.mekf.vector_sigma_floor_deg, in quadrature."""
    sensors, cfg = sc.sensors, sc.fsw.mekf
    floor = math.radians(cfg.vector_sigma_floor_deg)
    mag = math.hypot(magnetometer_sigma_t(sc, loop_clock(sc)) / weakest_field_t(sc),
                     math.radians(cfg.field_model_sigma_deg))
    sun = math.radians(sensors.sun.accuracy_deg) if sensors.sun is not None else math.inf
    horizon = (math.radians(sensors.horizon.accuracy_deg) if sensors.horizon is not None
               else math.inf)
    return np.hypot([mag, sun, horizon], floor)


def determination_weights(sc: Scenario) -> tuple[list[float], list[float]]:
    """(weights, weights_no_horizon) of [fsw.determination], given or computed: the normalised
    inverse variances a_i = sigma_i^-2 / sum_j sigma_j^-2 of ``direction_sigmas_rad`` (the
    QUEST measurement model, Shuster & Oh 1981; Markley & Crassidis 2014, ch. 5); an absent
    sensor weighs 0."""
    d = sc.fsw.determination
    inverse_variance = direction_sigmas_rad(sc) ** -2.0
    without_horizon = inverse_variance * [1.0, 1.0, 0.0]
    return ((d.weights or (inverse_variance / inverse_variance.sum()).tolist()),
            (d.weights_no_horizon or (without_horizon / without_horizon.sum()).tolist()))


def _determines_attitude(sc: Scenario) -> bool:
    """The controller solves Wahba's problem from the vector sensors (no estimator feeds it,
    and magnetic-lqr does not take the true attitude)."""
    fsw = sc.fsw
    fed = fsw.estimator != "none" and fsw.mekf.feeds_controller
    return not fed and (fsw.controller == "detumble-track" or (
        fsw.controller == "magnetic-lqr" and fsw.lqr.attitude == "determined"))


def computed_gains(sc: Scenario) -> dict:
    """The gains the run computes because the scenario gives none: {field path: value}."""
    fsw = sc.fsw
    out = {}
    if fsw.controller == "bdot" and fsw.bdot.gain is None:
        out["fsw.bdot.gain"] = default_bdot_gain(sc)
    if fsw.controller == "magnetic-lqr" and fsw.lqr.gains is None:
        out["fsw.lqr.gains"] = default_lqr_gain(sc).tolist()
    if _determines_attitude(sc):
        for name, value in zip(("weights", "weights_no_horizon"), determination_weights(sc),
                               strict=True):
            if getattr(fsw.determination, name) is None:
                out[f"fsw.determination.{name}"] = value
    return out


def build_controller(sc: Scenario):
    """The scenario's ``[fsw]`` controller (None for ``controller = "none"``)."""
    fsw = sc.fsw
    ts = fsw.period_s
    if fsw.controller == "none":
        return None
    if fsw.controller == "pointing":
        return pointing_controller(sc)
    if fsw.controller == "sequence":
        return sequence_controller(sc)
    if fsw.controller == "bdot":
        return bdot_controller(sc)
    weights, weights_no_horizon = determination_weights(sc)
    determination = VectorDetermination(jnp.asarray(weights), jnp.asarray(weights_no_horizon),
                                        fsw.determination.method)
    if fsw.controller == "magnetic-lqr":
        q = fsw.lqr
        K = {"compass1": K_LQR_COMPASS1, "reduced-yaw": K_LQR_REDUCED_YAW}.get(
            q.gains if isinstance(q.gains, str) else "", None)
        if q.gains is None:
            K = jnp.asarray(default_lqr_gain(sc))
        K = jnp.asarray(q.gains if K is None else K)
        return MagneticLQR(K, jnp.asarray(q.parasitic_dipole_am2), determination, ts,
                           math.cos(math.radians(q.nadir_cone_deg or 0.0)),  # no outage: unread
                           ideal_attitude=q.attitude == "ideal", outage=q.outage)
    det_cfg, trk, wheels = fsw.detumble, fsw.tracking, sc.actuators.wheels
    n = 2 * math.pi / sc.orbit.period_s
    k_w = det_cfg.gain_kw
    if k_w is None:
        xi = (math.radians(det_cfg.xi_deg) if det_cfg.xi_deg is not None
              else magnetic_equator_inclination(sc))
        k_w = float(normalised_bdot_gain(n, xi, float(np.linalg.eigvalsh(sc.inertia)[0])))
    return DetumbleTrack(
        k_w=k_w, bdot_filter=_butterworth(det_cfg.derivative_order,
                                          det_cfg.derivative_cutoff_rad_s, ts),
        exit_rate_per_s=det_cfg.exit_rate_per_s or 0.0,
        min_detumble_samples=round((det_cfg.min_time_s or 0.0) / ts),
        exit_samples=0 if det_cfg.exit_time_s is None else round(det_cfg.exit_time_s / ts),
        determination=determination,
        attitude_filter=_butterworth(trk.attitude_filter_order, trk.attitude_cutoff_rad_s, ts),
        rate_filter=_butterworth(trk.rate_filter_order, trk.rate_cutoff_rad_s, ts),
        k1=trk.k1, k2=trk.k2, mean_motion_rad_s=n, sample_time_s=ts,
        wheel_threshold_t=trk.wheel_threshold_t or 0.0,  # 0: unread (torquers only)
        inertia=jnp.asarray(sc.spacecraft.inertia_deployed_kg_m2 or sc.spacecraft.inertia_kg_m2),
        wheel_axes=jnp.asarray(wheels.axes if wheels else np.zeros((0, 3))),
        wheel_inertia=jnp.full(len(wheels.axes), wheels.rotor_inertia_kg_m2) if wheels
        else jnp.zeros(0),
        gyroscopic_compensation=trk.gyroscopic_compensation,
        use_wheels=trk.allocation == "magnetorquers-wheels", rate_source=trk.rate_source,
        initial_mode=1 if fsw.initial_mode == "track" else 0, filters=trk.filters,
        reference_rate=trk.reference_rate)


def _butterworth(order: int, cutoff_rad_s: float | None, ts: float):
    """The Butterworth filter of a phase; ``cutoff_rad_s`` None where the scenario needs none
    (a detumble phase that never runs, filters = false: the filter's output is unused), built
    at a tenth of the Nyquist rate so that the program keeps its shape."""
    return butterworth(order, cutoff_rad_s if cutoff_rad_s is not None else 0.1 * math.pi / ts,
                       ts)


def build_estimator(sc: Scenario, clock: LoopClock) -> MEKF:
    """The scenario's MEKF: the noise it assumes from the sensors' own models (the gyro's ARW
    and RRW, a bias instability's drift 2 sigma_b^2 / tau added to sigma_u^2; the star
    tracker's arcsec in its frame; the magnetometer's sigma, or peak / sqrt(3); the sun heads'
    and horizon sensor's accuracy) unless ``[fsw.mekf]`` gives them."""
    cfg, sensors = sc.fsw.mekf, sc.sensors
    gyro = sensors.gyro
    sigma_v = math.radians(cfg.sigma_v_deg_per_sqrt_h if cfg.sigma_v_deg_per_sqrt_h is not None
                           else gyro.arw_deg_per_sqrt_h) / 60.0
    if cfg.sigma_u_deg_per_h_per_sqrt_h is not None:
        sigma_u = math.radians(cfg.sigma_u_deg_per_h_per_sqrt_h) / 216000.0
    else:
        sigma_b = math.radians(gyro.bias_instability_deg_per_h) / 3600.0
        sigma_u = math.sqrt((math.radians(gyro.rrw_deg_per_h_per_sqrt_h) / 216000.0) ** 2
                            + 2 * sigma_b**2 / gyro.bias_correlation_s)
    P0 = (np.asarray(cfg.initial_covariance) if cfg.initial_covariance is not None else np.diag(
        [math.radians(cfg.initial_attitude_sigma_deg) ** 2] * 3
        + [(math.radians(cfg.initial_bias_sigma_deg_per_h) / 3600.0) ** 2] * 3))
    present = {"star_tracker": sensors.star_tracker is not None, "magnetometer": True,
               "sun": sensors.sun is not None, "horizon": sensors.horizon is not None}
    R_st = np.zeros((3, 3))
    if sensors.star_tracker is not None:
        st = StarTracker.from_config(sensors.star_tracker, clock, sc)
        R_st = st.frame @ np.diag(np.asarray(st.sigma_sensor_rad) ** 2) @ st.frame.T
    mag_sigma = magnetometer_sigma_t(sc, clock)
    sun_sigma = (float(np.mean(SunSensorHeads.from_config(sensors.sun, clock, sc).sigma_rad))
                 if sensors.sun is not None else 0.0)
    return MEKF(
        sample_time_s=clock.fsw_period_s, sigma_v=sigma_v, sigma_u=sigma_u, P0=jnp.asarray(P0),
        R_star_tracker=jnp.asarray(R_st), magnetometer_sigma_t=mag_sigma,
        field_model_sigma_rad=math.radians(cfg.field_model_sigma_deg), sun_sigma_rad=sun_sigma,
        horizon_sigma_rad=math.radians(sensors.horizon.accuracy_deg) if sensors.horizon
        else 0.0, vector_sigma_floor_rad=math.radians(cfg.vector_sigma_floor_deg),
        reset_nis=cfg.reset_nis, reset_samples=cfg.reset_samples,
        measurements=tuple(m for m in cfg.measurements if present[m]))


def bdot_controller(sc: Scenario) -> BDotController:
    """The ``[fsw.bdot]`` controller."""
    b, ts = sc.fsw.bdot, sc.fsw.period_s
    return BDotController(
        gain=b.gain if b.gain is not None else default_bdot_gain(sc),
        filter=StateVariableFilter(b.cutoff_rad_s, ts, b.discretisation),
        engage_delay_samples=math.ceil(b.engage_delay_s / ts - 1e-9))


def sequence_controller(sc: Scenario) -> SequenceController:
    """The ``[fsw.sequence]`` modes, each law built from its table (``adcskit.fsw.sequence``)."""
    seq, ts = sc.fsw.sequence, sc.fsw.period_s
    laws = tuple(bdot_controller(sc) if m.law == "bdot" else
                 pointing_controller(sc, guidance=m.guidance, dumping=m.dumping)
                 if m.law == "pointing" else Idle() for m in seq.modes)
    rules = tuple(
        TransitionRule(i, seq.index(tr.to), (tr.threshold_rad_s if tr.when == "rate-below"
                                             else tr.threshold_deg or 0.0),
                       round(tr.for_s / ts), condition=tr.when)
        for i, m in enumerate(seq.modes) for tr in m.transitions)
    clock = loop_clock(sc)
    return SequenceController(
        laws=laws, rules=rules,
        command_modes=jnp.asarray([seq.index(c.mode) for c in seq.commands], jnp.int64),
        command_windows_s=jnp.asarray([[c.start_s, c.end_s] for c in seq.commands],
                                      float).reshape(-1, 2),
        initial_mode=seq.index(seq.initial_mode), sample_time_s=ts,
        start_time_s=clock.fsw_phase_steps * clock.step_s,
        mode_names=tuple(m.name for m in seq.modes))


def pointing_gains(inertia, pointing):
    """(Kp, Kd, Ki) 3x3: Kp = 2 wn^2 I, Kd = 2 zeta wn I from the modal form, or the diagonal
    gains given."""
    if pointing.natural_frequency_rad_s is not None:
        wn, zeta = pointing.natural_frequency_rad_s, pointing.damping_ratio
        kp, kd = 2 * wn**2 * inertia, 2 * zeta * wn * inertia
    else:
        kp = np.diag(np.broadcast_to(pointing.kp_nm, 3)).astype(float)
        kd = np.diag(np.broadcast_to(pointing.kd_nm_s, 3)).astype(float)
    return kp, kd, np.diag(np.broadcast_to(pointing.ki_nm_per_s, 3)).astype(float)


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def pointing_guidance(sc: Scenario, table=None) -> Guidance:
    """The ``[fsw.pointing.guidance]`` target, or that of ``table`` (its ground point rotated
    from the GCRS -> ITRS matrix at epoch, see ``adcskit.fsw.guidance``)."""
    g = sc.fsw.pointing.guidance if table is None else table
    C0 = gcrs_to_itrs_matrix(time_scales(parse_epoch(sc.epoch_utc), np.zeros(1)))[0]
    return Guidance(jnp.asarray(_unit(g.boresight_body)), jnp.asarray(_unit(g.secondary_body)),
                    inertial_frame(g.q_target),
                    jnp.asarray(geodetic_to_ecef(g.latitude_deg, g.longitude_deg, g.altitude_m)),
                    jnp.asarray(C0), target=g.target, secondary_target=g.secondary_target)


def pointing_controller(sc: Scenario, knowledge=None, guidance=None,
                        dumping: bool | None = None) -> PointingController:
    """The ``[fsw.pointing]`` controller; ``knowledge`` (an estimator with init/step) replaces
    the scenario's attitude knowledge (``scenario_knowledge``), ``guidance`` (a guidance
    table) and ``dumping`` (on/off) those of ``[fsw.pointing]``."""
    p, wheels = sc.fsw.pointing, sc.actuators.wheels
    n = len(wheels.axes)
    axes = np.asarray(wheels.axes, float)
    axes = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    inertia = np.asarray(sc.spacecraft.inertia_deployed_kg_m2 or sc.spacecraft.inertia_kg_m2,
                         float)
    inertia = np.diag(inertia) if inertia.ndim == 1 else inertia
    kp, kd, ki = pointing_gains(inertia, p)
    bias = None if p.null_space_speed_rpm is None else p.null_space_speed_rpm * RAD_S_PER_RPM
    axes[wheels.failed] = 0.0  # the flight software allocates to the working wheels only
    allocation = WheelAllocation.of(
        axes, np.broadcast_to(wheels.rotor_inertia_kg_m2, n).astype(float),
        np.broadcast_to(wheels.max_torque_nm, n).astype(float), bias, p.null_space_gain_per_s,
        *(np.broadcast_to(f, n).astype(float) * p.friction_compensation
          for f in (wheels.coulomb_friction_nm, wheels.viscous_friction_nm_s_per_rad)))
    d = p.dumping
    dumping = MomentumDumping(d.gain_per_s, jnp.asarray(d.target_momentum_nms), d.start_nms,
                              d.stop_nms, sc.actuators.magnetorquer.max_dipole_am2) \
        if (d.enabled if dumping is None else dumping) else None
    clock = loop_clock(sc)
    start = clock.fsw_phase_steps * clock.step_s
    return PointingController(
        guidance=pointing_guidance(sc, guidance), allocation=allocation,
        knowledge=scenario_knowledge(sc) if knowledge is None else knowledge,
        inertia=jnp.asarray(inertia), kp=jnp.asarray(kp), kd=jnp.asarray(kd),
        kd_inv=jnp.asarray(np.linalg.inv(kd)),
        ki=jnp.asarray(ki), rate_limit_rad_s=p.rate_limit_rad_s or float("inf"),
        sample_time_s=sc.fsw.period_s, start_time_s=start, dumping=dumping,
        gyroscopic_compensation=p.gyroscopic_compensation, feed_forward=p.feed_forward)


def scenario_knowledge(sc: Scenario):
    """The pointing laws' attitude knowledge: the estimator's (``fsw.estimator = "mekf"``
    feeding the controller), else the ideal sensor."""
    if sc.fsw.estimator != "none" and sc.fsw.mekf.feeds_controller:
        return EstimatorKnowledge()
    return IdealKnowledge()


def _orbit_frame_at_epoch(sc: Scenario):
    """(A_ON, w_ON in orbit axes) at epoch for ``initial.relative_to``: the rate
    |r x v| / r^2 about the orbit normal."""
    r, v = epoch_position_velocity(sc)
    convention = "compass1" if sc.initial.relative_to == "compass1-orbit" else "nadir-x"
    A_on = np.asarray(orbit_frame(r[None], v[None], convention))[0]
    rate = np.linalg.norm(np.cross(r, v)) / (r @ r)
    w_on_o = np.array([0.0, -rate, 0.0]) if convention == "compass1" else np.array([0, 0, rate])
    return A_on, w_on_o


@functools.partial(jax.jit, static_argnames=("from_euler", "relative"))
def _attitude_and_rate(euler_312_deg, q_given, w_given, A_on, w_on_o, from_euler, relative):
    """(q_bn, w_bn) at t = 0; given w.r.t. the orbit frame: A_BN = A_BO A_ON and
    w_bn = w_bo + A_BO w_ON."""
    q = quaternion_from_matrix(euler.matrix_312(jnp.radians(euler_312_deg))) if from_euler \
        else q_given
    if not relative:
        return q, w_given
    return (quaternion_multiply(q, quaternion_from_matrix(A_on)),
            w_given + attitude_matrix(q) @ w_on_o)


@jax.jit
def _state(model: LoopModel, q, w0, key):
    s, euler_set = euler.angles_312(attitude_matrix(q)), jnp.zeros((), jnp.int64)
    if model.kinematics != "quaternion":
        s, euler_set = euler.switch_if_needed(s, euler_set, model.euler_tolerance)
    return LoopState(
        att=q if model.kinematics == "quaternion" else s, euler_set=euler_set, w=w0,
        spin=model.initial_spin(),
        deployed=jnp.zeros((), bool), sensors=tuple(c.init() for c in model.sensors),
        actuators=tuple(a.init() for a in model.actuators),
        fsw=model.controller.init() if model.controller is not None else {},
        step=jnp.zeros((), jnp.int64), key=key)


def initial_state(model: LoopModel, sc: Scenario, key) -> LoopState:
    """The loop state at t = 0."""
    return _state(model, *_initial_attitude(sc), key)


def initial_states(model: LoopModel, runs: list, model_axis=None) -> LoopState:
    """The batch state at t = 0 of ``runs`` (a leading run axis, one step counter), each
    run's key from its seed: ``initial_state`` of every run, with one compiled call for the
    batch. ``model_axis``: None for one model shared by the runs, 0 for a stacked one."""
    q, w0 = (np.stack(x) for x in zip(*map(_initial_attitude, runs), strict=True))
    keys = jax.vmap(jax.random.PRNGKey)(np.array([sc.simulation.seed for sc in runs]))
    state = jax.vmap(_state, in_axes=(model_axis, 0, 0, 0))(model, q, w0, keys)
    return dataclasses.replace(state, step=jnp.zeros((), jnp.int64))


def _initial_attitude(sc: Scenario):
    """(q_bn, w_bn) at t = 0 from the [initial] table (as given when it is inertial)."""
    ini = sc.initial
    q, w = np.asarray(ini.q_bn, float), np.asarray(ini.w_bn_body_rad_s, float)
    relative = ini.relative_to != "inertial"
    if ini.euler_312_deg is None and not relative:
        return q, w
    A_on, w_on_o = _orbit_frame_at_epoch(sc) if relative else (np.eye(3), np.zeros(3))
    return _attitude_and_rate(np.asarray(ini.euler_312_deg or [0.0, 0.0, 0.0], float), q, w,
                              A_on, w_on_o, from_euler=ini.euler_312_deg is not None,
                              relative=relative)
