"""From a validated Scenario to the loop's components and initial state."""

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np

from adcskit.actuators.magnetorquer import Magnetorquers
from adcskit.actuators.reaction_wheel import ReactionWheels
from adcskit.disturbances.facets import SPEED_OF_LIGHT, box_facets, facets_from_arrays
from adcskit.dynamics import euler
from adcskit.dynamics.quaternion import attitude_matrix, quaternion_from_matrix
from adcskit.fsw.bdot import BDotController, StateVariableFilter
from adcskit.scenario import Scenario
from adcskit.sensors.gyro import Gyro
from adcskit.sensors.horizon import HorizonSensor
from adcskit.sensors.magnetometer import Magnetometer
from adcskit.sensors.noise import misalignment_matrix, sigma_from_density
from adcskit.sensors.sun_sensor import COMPASS1_BORESIGHTS, sun_sensor_heads
from adcskit.sim import DISTURBANCES, LoopModel

NT = 1e-9
RPM = 2 * math.pi / 60
DEG_PER_H = math.radians(1.0) / 3600.0


def microsat_facets(body, panels):
    """70 cm cube and, deployed, four 70 x 70 x 1 cm panels along +-y_b with normals +-z_b
    (Pareschi et al. 2024, §3.1); each panel contributes its two faces, both placed on the
    panel's mid-plane (thin plates, so that the symmetric spacecraft feels no SRP torque, as
    the document finds)."""
    area, normal, centre, rho, cd = box_facets([0.7, 0.7, 0.7], body, body[3])
    deployed_only = [0.0] * 6
    for y in (0.7, 1.4, -0.7, -1.4):
        for nz in (1.0, -1.0):
            area.append(0.49)
            normal.append([0.0, 0.0, nz])
            centre.append([0.0, y, 0.0])
            rho.append(panels)
            cd.append(panels[3])
            deployed_only.append(1.0)
    return area, normal, centre, rho, cd, deployed_only


def build_facets(sc: Scenario):
    g = sc.spacecraft.geometry
    coeff = lambda c: (c.rho_s, c.rho_d, c.rho_a, c.drag_coefficient)  # noqa: E731
    if g.preset == "none":
        return None
    deployed_only = None
    if g.preset in ("cube", "box"):
        sides = [g.cube_side_m] * 3 if g.preset == "cube" else g.box_sides_m
        area, normal, centre, rho, cd = box_facets(sides, coeff(g.body)[:3],
                                                   g.body.drag_coefficient)
    elif g.preset == "microsat":
        area, normal, centre, rho4, _, deployed_only = microsat_facets(coeff(g.body),
                                                                       coeff(g.panels))
        rho = [r[:3] for r in rho4]
        cd = [r[3] for r in rho4]
        if sc.spacecraft.inertia_deployed_kg_m2 is None:  # never stowed: panels always out
            deployed_only = None
    else:
        area = [f.area_m2 for f in g.facets]
        normal = [f.normal for f in g.facets]
        centre = [f.centre_m for f in g.facets]
        rho = [(f.rho_s, f.rho_d, f.rho_a) for f in g.facets]
        cd = [f.drag_coefficient for f in g.facets]
    return facets_from_arrays(area, normal, centre, rho, cd, sc.spacecraft.cg_m, deployed_only)


def _steps(period_s, step_s):
    return max(1, round(period_s / step_s))


def build_model(sc: Scenario) -> LoopModel:
    sim, fsw, sens, act = sc.simulation, sc.fsw, sc.sensors, sc.actuators
    h = sim.step_s
    I_s = np.asarray(sc.inertia)
    I_d = (np.asarray(sc.spacecraft.inertia_deployed_kg_m2)
           if sc.spacecraft.inertia_deployed_kg_m2 is not None else I_s)
    inertia = jnp.asarray(np.stack([I_s, I_d]))
    env = sc.environment
    flags = {"gravity_gradient": env.gravity_gradient, "drag": env.drag, "srp": env.srp,
             "magnetic": env.residual_dipole}
    mag = sens.magnetometer
    mag_rate = 1 / fsw.period_s if mag.rate_hz is None else mag.rate_hz
    if mag.noise_peak_nt is not None:
        kind, noise = "uniform", mag.noise_peak_nt * NT
    elif mag.noise_density_nt_per_sqrt_hz is not None:
        kind, noise = "gaussian", float(sigma_from_density(mag.noise_density_nt_per_sqrt_hz * NT,
                                                           1 / mag_rate))
    elif mag.noise_sigma_nt:
        kind, noise = "gaussian", mag.noise_sigma_nt * NT
    else:
        kind, noise = "none", 0.0
    magnetometer = Magnetometer(
        misalignment=misalignment_matrix(np.radians(mag.misalignment_deg)),
        scale_factor=jnp.asarray(mag.scale_factor), bias_t=jnp.asarray(mag.bias_nt) * NT,
        periodic_amplitude_t=jnp.asarray(mag.periodic_amplitude_nt) * NT,
        periodic_period_s=mag.periodic_period_s or 1.0,  # none: the amplitude is zero
        periodic_phase_rad=math.radians(mag.periodic_phase_deg), noise_t=noise,
        resolution_t=mag.resolution_nt * NT,
        coil_coupling_t_per_am2=jnp.asarray(mag.coil_coupling_t_per_am2), noise_kind=kind)
    periods = [_steps(1 / mag_rate, h), 1, 1, 1]
    sun = None
    if sens.sun is not None:
        bs = COMPASS1_BORESIGHTS if sens.sun.layout == "compass1" else sens.sun.boresights
        mis = np.broadcast_to(np.asarray(misalignment_matrix(np.radians(
            sens.sun.misalignment_deg))), (len(bs), 3, 3))
        sun = sun_sensor_heads(bs, sens.sun.fov_deg, sens.sun.accuracy_deg, mis)
        periods[1] = _steps(1 / (sens.sun.rate_hz or 1 / fsw.period_s), h)
    horizon = None
    if sens.horizon is not None:
        hz = sens.horizon
        b = np.asarray(hz.boresight) / np.linalg.norm(hz.boresight)
        horizon = HorizonSensor(jnp.asarray(b), misalignment_matrix(np.radians(
            hz.misalignment_deg)), math.cos(math.radians(hz.fov_deg / 2)),
            math.radians(hz.accuracy_deg))
        periods[2] = _steps(1 / hz.rate_hz, h)
    gyro = None
    if sens.gyro is not None:
        gy = sens.gyro
        rate = gy.rate_hz or 1 / fsw.period_s
        gyro = Gyro(misalignment_matrix(np.radians(gy.misalignment_deg)),
                    math.radians(gy.arw_deg_per_sqrt_h) / 60.0,
                    gy.bias_instability_deg_per_h * DEG_PER_H, gy.bias_correlation_s,
                    jnp.asarray(gy.initial_bias_deg_per_h) * DEG_PER_H, 1 / rate)
        periods[3] = _steps(1 / rate, h)
    mtq = act.magnetorquer
    torquers = Magnetorquers(
        jnp.full(3, np.asarray(mtq.max_dipole_am2, float)), mtq.quantisation_am2,
        mtq.rate_limit_am2_s, mtq.noise_am2, mtq.time_constant_s,
        mtq.turns_area_m2 or math.inf, mtq.saturation,  # no N A given: no current reported
        noisy=mtq.noise_am2 > 0, lagged=mtq.time_constant_s > 0)
    wheels = None
    if act.wheels is not None:
        wh = act.wheels
        axes = np.asarray(wh.axes, float)
        n = len(axes)
        wheels = ReactionWheels(
            jnp.asarray(axes / np.linalg.norm(axes, axis=1, keepdims=True)),
            jnp.full(n, wh.rotor_inertia_kg_m2), jnp.full(n, wh.max_speed_rpm * RPM),
            jnp.full(n, wh.max_torque_nm), wh.torque_rate_limit_nm_s, wh.torque_noise_nm,
            wh.speed_noise_rpm * RPM)
    controller = build_controller(sc)
    deploy = sc.spacecraft.deploy_time_s
    return LoopModel(
        inertia=inertia, inertia_inv=jnp.linalg.inv(inertia), facets=build_facets(sc),
        residual_dipole_am2=jnp.asarray(sc.spacecraft.residual_dipole_am2),
        srp_pressure_pa=env.solar_flux_w_m2 / SPEED_OF_LIGHT, reflectance=env.reflectance,
        euler_tolerance=sc.dynamics.euler_switch_tolerance, magnetometer=magnetometer,
        sun_sensors=sun, horizon=horizon, gyro=gyro, controller=controller, torquers=torquers,
        wheels=wheels, step_s=h, ephemeris_step_s=sim.ephemeris_step_s,
        fsw_period_steps=_steps(fsw.period_s, h), steps_per_log=_steps(sim.log_interval_s, h),
        tdm_window_steps=round(mtq.measurement_window_s / h), sensor_period_steps=tuple(periods),
        deploy_step=-1 if deploy is None else round(deploy / h),
        deployable=sc.spacecraft.inertia_deployed_kg_m2 is not None,
        kinematics=sc.dynamics.kinematics,
        disturbances=tuple(d for d in DISTURBANCES if flags[d]), srp_model=env.srp_model,
    )


_EPOCH_STATES: dict = {}


def epoch_position_velocity(sc: Scenario):
    """(r, v) GCRS at epoch, computed once per orbit and epoch (campaign runs share them)."""
    from adcskit.ephemeris.table import truth_orbit
    from adcskit.ephemeris.time import gcrs_to_itrs_matrix, parse_epoch, time_scales

    key = (sc.epoch_utc, sc.orbit.model_dump_json())
    if key not in _EPOCH_STATES:
        t = np.array([0.0])
        ts = time_scales(parse_epoch(sc.epoch_utc), t)
        r, v = truth_orbit(sc.orbit, t, ts, gcrs_to_itrs_matrix(ts))
        _EPOCH_STATES[key] = (r[0], v[0])
    return _EPOCH_STATES[key]


def magnetic_equator_inclination(sc: Scenario) -> float:
    """xi [rad]: angle between the orbit plane and the magnetic equator at epoch (the orbit
    normal against the IGRF dipole axis)."""
    from adcskit.ephemeris.igrf import dipole_parameters
    from adcskit.ephemeris.time import gcrs_to_itrs_matrix, parse_epoch, time_scales

    r, v = epoch_position_velocity(sc)
    ts = time_scales(parse_epoch(sc.epoch_utc), np.array([0.0]))
    _, theta, phi = dipole_parameters(ts.jd_utc[0] + ts.jd_utc[1])
    axis_ecef = np.array([np.sin(theta[0]) * np.cos(phi[0]), np.sin(theta[0]) * np.sin(phi[0]),
                          np.cos(theta[0])])
    axis = gcrs_to_itrs_matrix(ts)[0].T @ axis_ecef
    h = np.cross(r, v)
    return float(np.arccos(abs(h @ axis) / np.linalg.norm(h)))


def dipole_b0_t(sc: Scenario) -> float:
    from adcskit.ephemeris.igrf import dipole_parameters
    from adcskit.ephemeris.time import parse_epoch, utc_jd

    return float(dipole_parameters(sum(utc_jd(parse_epoch(sc.epoch_utc))))[0][0])


def semi_major_axis_m(sc: Scenario) -> float:
    from adcskit.ephemeris.constants import MU_EARTH
    from adcskit.sim import orbital_period_s

    return (MU_EARTH * (orbital_period_s(sc) / (2 * math.pi)) ** 2) ** (1 / 3)


def perigee_radius_m(sc: Scenario) -> float:
    from adcskit.ephemeris.orbit import parse_tle

    orb = sc.orbit
    e = parse_tle(orb.tle_line1, orb.tle_line2).ecco if orb.model == "sgp4" else orb.eccentricity
    return semi_major_axis_m(sc) * (1 - e)


def default_bdot_gain(sc: Scenario) -> float:
    """fsw.bdot.gain not given: the bound of Gießelmann eq. 7.3 for this spacecraft
    (``adcskit.design.default_gains.bdot_gain``)."""
    from adcskit.design.default_gains import bdot_gain
    from adcskit.sim import orbital_period_s

    return bdot_gain(sc.actuators.magnetorquer.max_dipole_am2,
                     float(np.linalg.norm(sc.initial.w_bn_body_rad_s)),
                     2 * math.pi / orbital_period_s(sc), dipole_b0_t(sc), perigee_radius_m(sc))


def default_lqr_gain(sc: Scenario) -> np.ndarray:
    """fsw.lqr.gains not given: the LQR synthesised for this inertia and orbit
    (``adcskit.design.default_gains.lqr_gain_for``)."""
    from adcskit.design.default_gains import lqr_gain_for

    inertia = sc.spacecraft.inertia_deployed_kg_m2 or sc.spacecraft.inertia_kg_m2
    return lqr_gain_for(np.diag(np.asarray(inertia, float)), semi_major_axis_m(sc),
                        magnetic_equator_inclination(sc), dipole_b0_t(sc))


def computed_gains(sc: Scenario) -> dict:
    """The gains the run computes because the scenario gives none: {field path: value}."""
    fsw = sc.fsw
    if fsw.controller == "bdot" and fsw.bdot.gain is None:
        return {"fsw.bdot.gain": default_bdot_gain(sc)}
    if fsw.controller == "magnetic-lqr" and fsw.lqr.gains is None:
        return {"fsw.lqr.gains": default_lqr_gain(sc).tolist()}
    return {}


def build_controller(sc: Scenario):
    from adcskit.fsw.control import K_LQR_COMPASS1, K_LQR_REDUCED_YAW, normalised_bdot_gain
    from adcskit.fsw.filters import butterworth
    from adcskit.fsw.modes import DetumbleTrack, MagneticLQR, VectorDetermination
    from adcskit.sim import orbital_period_s

    fsw = sc.fsw
    ts = fsw.period_s
    if fsw.controller == "none":
        return None
    if fsw.controller == "bdot":
        b = fsw.bdot
        return BDotController(
            gain=b.gain if b.gain is not None else default_bdot_gain(sc),
            filter=StateVariableFilter(b.cutoff_rad_s, ts, b.discretisation),
            engage_delay_samples=math.ceil(b.engage_delay_s / ts - 1e-9))
    d = fsw.determination
    determination = VectorDetermination(jnp.asarray(d.weights), jnp.asarray(d.weights_no_horizon),
                                        d.method)
    if fsw.controller == "magnetic-lqr":
        q = fsw.lqr
        K = {"compass1": K_LQR_COMPASS1, "reduced-yaw": K_LQR_REDUCED_YAW}.get(
            q.gains if isinstance(q.gains, str) else "", None)
        if q.gains is None:
            K = jnp.asarray(default_lqr_gain(sc))
        K = jnp.asarray(q.gains) if K is None else K
        return MagneticLQR(K, jnp.asarray(q.parasitic_dipole_am2), determination, ts,
                           math.cos(math.radians(q.nadir_cone_deg)),
                           ideal_attitude=q.attitude == "ideal", outage=q.outage)
    det_cfg, trk, wheels = fsw.detumble, fsw.tracking, sc.actuators.wheels
    n = 2 * math.pi / orbital_period_s(sc)
    k_w = det_cfg.gain_kw
    if k_w is None:
        xi = (math.radians(det_cfg.xi_deg) if det_cfg.xi_deg is not None
              else magnetic_equator_inclination(sc))
        k_w = float(normalised_bdot_gain(n, xi, float(np.linalg.eigvalsh(sc.inertia)[0])))
    return DetumbleTrack(
        k_w=k_w, bdot_filter=butterworth(det_cfg.derivative_order,
                                         det_cfg.derivative_cutoff_rad_s, ts),
        exit_rate_per_s=det_cfg.exit_rate_per_s,
        min_detumble_samples=round(det_cfg.min_time_s / ts),
        exit_samples=0 if det_cfg.exit_time_s is None else round(det_cfg.exit_time_s / ts),
        determination=determination,
        attitude_filter=butterworth(trk.attitude_filter_order, trk.attitude_cutoff_rad_s, ts),
        rate_filter=butterworth(trk.rate_filter_order, trk.rate_cutoff_rad_s, ts),
        k1=trk.k1, k2=trk.k2, mean_motion_rad_s=n, sample_time_s=ts,
        wheel_threshold_t=trk.wheel_threshold_t,
        inertia=jnp.asarray(sc.spacecraft.inertia_deployed_kg_m2 or sc.spacecraft.inertia_kg_m2),
        wheel_axes=jnp.asarray(wheels.axes if wheels else np.zeros((0, 3))),
        wheel_inertia=jnp.full(len(wheels.axes), wheels.rotor_inertia_kg_m2) if wheels
        else jnp.zeros(0),
        gyroscopic_compensation=trk.gyroscopic_compensation,
        use_wheels=trk.allocation == "magnetorquers-wheels", rate_source=trk.rate_source,
        initial_mode=1 if fsw.initial_mode == "track" else 0, filters=trk.filters,
        reference_rate=trk.reference_rate)


def _orbit_frame_at_epoch(sc: Scenario):
    """(A_ON, w_ON in orbit axes) at epoch for ``initial.relative_to``: the rate
    |r x v| / r^2 about the orbit normal."""
    from adcskit.ephemeris.frames import orbit_frame

    r, v = epoch_position_velocity(sc)
    convention = "compass1" if sc.initial.relative_to == "compass1-orbit" else "nadir-x"
    A_on = orbit_frame(r[None], v[None], convention)[0]
    rate = np.linalg.norm(np.cross(r, v)) / (r @ r)
    w_on_o = np.array([0.0, -rate, 0.0]) if convention == "compass1" else np.array([0, 0, rate])
    return A_on, w_on_o


@functools.partial(jax.jit, static_argnames=("from_euler", "relative"))
def _attitude_and_rate(euler_312_deg, q_given, w_given, A_on, w_on_o, from_euler, relative):
    """(q_bn, w_bn) at t = 0; given w.r.t. the orbit frame: A_BN = A_BO A_ON and
    w_bn = w_bo + A_BO w_ON."""
    from adcskit.dynamics.quaternion import quaternion_multiply

    q = quaternion_from_matrix(euler.matrix_312(jnp.radians(euler_312_deg))) if from_euler \
        else q_given
    if not relative:
        return q, w_given
    return (quaternion_multiply(q, quaternion_from_matrix(A_on)),
            w_given + attitude_matrix(q) @ w_on_o)


@jax.jit
def _state(model: LoopModel, q, w0, speed, key):
    s, euler_set = euler.angles_312(attitude_matrix(q)), jnp.zeros((), jnp.int64)
    if model.kinematics != "quaternion":
        s, euler_set = euler.switch_if_needed(s, euler_set, model.euler_tolerance)
    n_w = speed.shape[0]
    readings = {"b_meas": jnp.zeros(3)}
    if model.sun_sensors is not None:
        readings.update(sun_meas=jnp.zeros(3), sun_valid=jnp.zeros((), bool))
    if model.horizon is not None:
        readings.update(nadir_meas=jnp.zeros(3), nadir_valid=jnp.zeros((), bool))
    if model.gyro is not None:
        readings.update(w_meas=jnp.zeros(3), gyro_bias=model.gyro.init_bias())
    if model.wheels is not None:
        readings["wheel_speed_meas"] = speed
    return {
        "att": q if model.kinematics == "quaternion" else s, "euler_set": euler_set,
        "w": w0, "wheel_speed": speed,
        "deployed": jnp.zeros((), bool), "m_cmd": jnp.zeros(3), "m_act": jnp.zeros(3),
        "wheel_cmd": jnp.zeros(n_w), "readings": readings,
        "fsw": model.controller.init() if model.controller is not None else {},
        "charge_c": jnp.zeros(()), "step": jnp.zeros((), jnp.int64), "key": key,
    }


def initial_state(model: LoopModel, sc: Scenario, key):
    """The loop state at t = 0 (two compiled calls, so that campaigns build thousands fast)."""
    ini = sc.initial
    relative = ini.relative_to != "inertial"
    A_on, w_on_o = _orbit_frame_at_epoch(sc) if relative else (np.eye(3), np.zeros(3))
    q, w0 = _attitude_and_rate(np.asarray(ini.euler_312_deg or [0.0, 0.0, 0.0], float),
                               np.asarray(ini.q_bn, float), np.asarray(ini.w_bn_body_rad_s, float),
                               A_on, w_on_o, from_euler=ini.euler_312_deg is not None,
                               relative=relative)
    n_w = 0 if model.wheels is None else model.wheels.axes_body.shape[0]
    wh = sc.actuators.wheels
    speed = (np.zeros(n_w) if wh is None or wh.initial_speed_rpm is None
             else np.asarray(wh.initial_speed_rpm, float) * RPM)
    return _state(model, q, w0, speed, key)
