"""The attitude loop: truth dynamics, environment, sensors, flight software and actuators.

One compiled program per scenario shape. Time advances by an integer step counter n
(t = n h). Within each step, in order: the sensors that are due sample (each every N_s steps,
held in between), the flight software runs when due and its commands pass through the
actuator models (held until the next command), the state is logged at the start of each
logging interval, then one RK4 step integrates the truth dynamics. Multi-rate logic uses
integer step counts only. With time-division multiplexing the coils are off for the first
``tdm_window_steps`` of each flight-software period; the magnetometer samples and the flight
software runs at the end of that window.

The loop is ``lax.scan`` over logging intervals around a ``lax.fori_loop`` over steps; only
the decimated log leaves the loop. Long runs go in segments (one compiled function) so that a
progress bar can follow them.
"""

import dataclasses
import functools
import math
import time
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from adcskit._linalg import mv
from adcskit._pytree import pytree_dataclass, static
from adcskit.actuators.magnetorquer import Magnetorquers, magnetic_torque
from adcskit.actuators.reaction_wheel import ReactionWheels
from adcskit.disturbances.facets import Facets, drag_force_torque, srp_force_torque
from adcskit.disturbances.gravity_gradient import gravity_gradient_torque
from adcskit.disturbances.magnetic import residual_dipole_torque
from adcskit.dynamics import euler
from adcskit.dynamics.quaternion import (
    attitude_matrix,
    normalize,
    quaternion_derivative,
    quaternion_from_matrix,
)
from adcskit.dynamics.rigid_body import angular_acceleration, rk4_step
from adcskit.ephemeris.table import build_ephemeris, interpolate_packed, pack
from adcskit.scenario import Scenario, load_scenario, realise
from adcskit.sensors.gyro import Gyro
from adcskit.sensors.horizon import HorizonSensor
from adcskit.sensors.magnetometer import Magnetometer
from adcskit.sensors.noise import sensor_key
from adcskit.sensors.sun_sensor import SunSensorHeads

# name: (unit, description); a run logs those its scenario produces
LOG_SIGNALS = {
    "q_bn": ("1", "attitude quaternion of A_BN, scalar last"),
    "w_bn_body": ("rad/s", "body angular rate w.r.t. inertial, body axes"),
    "b_body": ("T", "true geomagnetic field, body axes"),
    "b_meas": ("T", "magnetometer measurement, body axes"),
    "m_cmd": ("A m^2", "commanded magnetic dipole after the actuator model, body axes"),
    "m_act": ("A m^2", "dipole the coils produce (RL lag, multiplexing), body axes"),
    "torque_control": ("N m", "magnetic control torque m x B, body axes"),
    "torque_wheels": ("N m", "reaction of the wheel motors on the body, -h_w', body axes"),
    "torque_gravity_gradient": ("N m", "gravity-gradient torque, body axes"),
    "torque_drag": ("N m", "aerodynamic torque, body axes"),
    "torque_srp": ("N m", "solar-radiation-pressure torque, body axes"),
    "torque_magnetic": ("N m", "residual-dipole torque D x B, body axes"),
    "sun_meas": ("1", "measured Sun unit vector, body axes (zero when invalid)"),
    "sun_valid": ("1", "sun sensor output valid"),
    "nadir_meas": ("1", "measured nadir unit vector, body axes (zero when invalid)"),
    "nadir_valid": ("1", "horizon sensor output valid"),
    "w_meas": ("rad/s", "gyro measurement, body axes"),
    "sun_body": ("1", "true Sun unit vector, body axes"),
    "nadir_body": ("1", "true nadir unit vector, body axes"),
    "wheel_speed": ("rad/s", "wheel speeds"),
    "wheel_torque": ("N m", "applied wheel motor torques"),
    "euler_angles": ("rad", "active Euler angle set (phi, theta, psi)"),
    "euler_set": ("1", "active Euler set: 0 = 312, 1 = 313"),
    "deployed": ("1", "deployed configuration"),
    "illumination": ("1", "visible fraction of the solar disc"),
    "charge_c": ("C", "charge drawn by the coils since the start (Giesselmann eq. 7.5)"),
    "q_est": ("1", "flight software's attitude estimate (A_BN or A_BO, see its controller)"),
    "w_est": ("rad/s", "flight software's body-rate estimate"),
    "mode": ("1", "flight-software mode (see its controller)"),
    "r_eci": ("m", "truth position, ECI (GCRS)"),
    "v_eci": ("m/s", "truth velocity, ECI (GCRS)"),
}
DISTURBANCES = ("gravity_gradient", "drag", "srp", "magnetic")


@pytree_dataclass
class LoopModel:
    """Everything the compiled loop needs besides the ephemeris arrays and the state."""

    inertia: jnp.ndarray  # (2, 3, 3): stowed, deployed
    inertia_inv: jnp.ndarray
    facets: Facets | None
    residual_dipole_am2: jnp.ndarray
    srp_pressure_pa: float
    reflectance: float
    euler_tolerance: float
    magnetometer: Magnetometer
    sun_sensors: SunSensorHeads | None
    horizon: HorizonSensor | None
    gyro: Gyro | None
    controller: object
    torquers: Magnetorquers
    wheels: ReactionWheels | None
    step_s: float = static()
    ephemeris_step_s: float = static()
    fsw_period_steps: int = static()
    steps_per_log: int = static()
    tdm_window_steps: int = static(0)
    sensor_period_steps: tuple = static((1, 1, 1, 1))  # magnetometer, sun, horizon, gyro
    deploy_step: int = static(-1)
    deployable: bool = static(False)
    kinematics: str = static("quaternion")
    disturbances: tuple = static(("gravity_gradient",))
    srp_model: str = static("optical")
    eph_layout: tuple = static(())  # columns of the packed ephemeris (see ``with_ephemeris``)

    # --- environment and attitude -------------------------------------------------------
    def environment(self, eph, t):
        return interpolate_packed(eph, self.eph_layout, self.ephemeris_step_s, t)

    def with_ephemeris(self, arrays: dict):
        """(model, table): the model reading ``arrays`` packed into one table."""
        table, layout = pack(arrays)
        return dataclasses.replace(self, eph_layout=layout), table

    def attitude(self, att, euler_set):
        if self.kinematics == "quaternion":
            return attitude_matrix(att)
        return euler.euler_matrix(att, euler_set)

    def quaternion(self, s):
        """q_bn of the state, whatever the kinematics."""
        if self.kinematics == "quaternion":
            return s["att"]
        return quaternion_from_matrix(self.attitude(s["att"], s["euler_set"]))

    def disturbance_torques(self, A, w, env, deployed):
        out = {}
        facets = self.facets.configured(deployed) if self.facets is not None else None
        if "drag" in self.disturbances:
            _, out["torque_drag"] = drag_force_torque(
                facets, mv(A, env["v_rel_eci"]), w, env["density"])
        if "srp" in self.disturbances:
            _, out["torque_srp"] = srp_force_torque(
                facets, mv(A, env["sun_eci"]), env["illumination"], self.srp_pressure_pa,
                self.srp_model, self.reflectance)
        return out

    def torques(self, A, w, env, m_act, inertia, deployed):
        b_body = mv(A, env["b_eci"])
        out = {"b_body": b_body, "torque_control": magnetic_torque(m_act, b_body)}
        if "gravity_gradient" in self.disturbances:
            out["torque_gravity_gradient"] = gravity_gradient_torque(inertia, mv(A, env["r_eci"]))
        if "magnetic" in self.disturbances:
            out["torque_magnetic"] = residual_dipole_torque(self.residual_dipole_am2, b_body)
        out.update(self.disturbance_torques(A, w, env, deployed))
        return out

    # --- sensors, flight software, actuators --------------------------------------------
    def _due(self, n, period, phase=0):
        return (n - phase) % period == 0

    def sample_sensors(self, s, eph):
        n, t = s["step"], s["step"] * self.step_s
        env = self.environment(eph, t)
        A = self.attitude(s["att"], s["euler_set"])
        r = dict(s["readings"])
        key = s["key"]
        p_mag, p_sun, p_hor, p_gyr = self.sensor_period_steps
        r["b_meas"] = jax.lax.cond(
            self._due(n, p_mag, self.tdm_window_steps),
            lambda: self.magnetometer.measure(sensor_key(key, 0, n), mv(A, env["b_eci"]), t,
                                              s["m_act"]),
            lambda: r["b_meas"])
        if self.sun_sensors is not None:
            r["sun_meas"], r["sun_valid"] = jax.lax.cond(
                self._due(n, p_sun),
                lambda: self.sun_sensors.measure(sensor_key(key, 1, n), mv(A, env["sun_eci"]),
                                                 env["illumination"])[:2],
                lambda: (r["sun_meas"], r["sun_valid"]))
        if self.horizon is not None:
            r_hat = env["r_eci"] / jnp.linalg.norm(env["r_eci"])
            r["nadir_meas"], r["nadir_valid"] = jax.lax.cond(
                self._due(n, p_hor),
                lambda: self.horizon.measure(sensor_key(key, 2, n), -mv(A, r_hat)),
                lambda: (r["nadir_meas"], r["nadir_valid"]))
        if self.gyro is not None:
            r["w_meas"], r["gyro_bias"] = jax.lax.cond(
                self._due(n, p_gyr),
                lambda: self.gyro.measure(sensor_key(key, 3, n), s["w"], r["gyro_bias"]),
                lambda: (r["w_meas"], r["gyro_bias"]))
        if self.wheels is not None:
            r["wheel_speed_meas"] = self.wheels.measure_speed(sensor_key(key, 4, n),
                                                              s["wheel_speed"])
        return {**s, "readings": r}

    def flight_software(self, s, eph):
        n = s["step"]
        if self.controller is None:
            return s
        env = self.environment(eph, n * self.step_s)
        refs = {k.removeprefix("onboard_"): v for k, v in env.items() if k.startswith("onboard_")}
        # an ideal attitude sensor beside the modelled ones, formed only when the FSW runs
        readings = {**s["readings"], "q_true": self.quaternion(s), "w_true": s["w"]}
        fsw, cmd = self.controller.step(s["fsw"], readings, refs)
        dt = self.fsw_period_steps * self.step_s
        s = {**s, "fsw": fsw}
        if "m_req" in cmd:
            s["m_cmd"] = self.torquers.command(cmd["m_req"], sensor_key(s["key"], 5, n),
                                               s["m_cmd"], dt)
        if self.wheels is not None and "wheel_torque" in cmd:
            s["wheel_cmd"] = self.wheels.command(sensor_key(s["key"], 6, n), cmd["wheel_torque"],
                                                 s["wheel_cmd"], dt)
        if self.deployable and "deploy" in cmd:
            s = self.deploy_if(s, cmd["deploy"])
        return s

    def deploy_if(self, s, flag):
        """Switch to the deployed inertia, conserving angular momentum: I_d w+ = I_s w-."""
        go = flag & ~s["deployed"]
        w_new = self.inertia_inv[1] @ (self.inertia[0] @ s["w"])
        return {**s, "w": jnp.where(go, w_new, s["w"]), "deployed": s["deployed"] | go}

    def before_step(self, s, eph):
        """Sensors and flight software that are due at this step."""
        s = self.sample_sensors(s, eph)
        s = jax.lax.cond(self._due(s["step"], self.fsw_period_steps, self.tdm_window_steps),
                         lambda x: self.flight_software(x, eph), lambda x: x, s)
        if self.deployable and self.deploy_step >= 0:
            s = self.deploy_if(s, s["step"] == self.deploy_step)
        return s

    def coil_target(self, s):
        if self.tdm_window_steps == 0:
            return s["m_cmd"]
        in_window = (s["step"] % self.fsw_period_steps) < self.tdm_window_steps
        return jnp.where(in_window, 0.0, s["m_cmd"])

    # --- truth propagation --------------------------------------------------------------
    def propagate(self, s, eph):
        """One RK4 step of attitude, rate and wheel speeds with the held commands."""
        h, t0 = self.step_s, s["step"] * self.step_s
        target = self.coil_target(s)
        # the coils' response over the step; its exact mean acts during the step
        m_end, m_mean = self.torquers.respond(s["m_act"], target, h)
        inertia, inertia_inv = self.current_inertia(s)
        wheel_tau = (self.wheels.applied_torque(s["wheel_cmd"], s["wheel_speed"])
                     if self.wheels is not None else s["wheel_cmd"])
        euler_set = s["euler_set"]

        def f(t, x):
            att, w, speed = x
            A = self.attitude(att, euler_set)
            tq = self.torques(A, w, self.environment(eph, t), m_mean, inertia, s["deployed"])
            tau_ext = sum(v for key, v in tq.items() if key.startswith("torque_"))
            h_w, h_w_dot = jnp.zeros(3), jnp.zeros(3)
            dspeed = jnp.zeros_like(speed)
            if self.wheels is not None:
                h_w = self.wheels.momentum_body(speed)
                h_w_dot = jnp.sum(wheel_tau[:, None] * self.wheels.axes_body, 0)
                dspeed = wheel_tau / self.wheels.rotor_inertia_kg_m2
            dw = angular_acceleration(inertia, inertia_inv, w, tau_ext, h_w, h_w_dot)
            datt = (quaternion_derivative(att, w) if self.kinematics == "quaternion"
                    else euler.euler_rates(att, w, euler_set))
            return datt, dw, dspeed

        att, w, speed = rk4_step(f, t0, (s["att"], s["w"], s["wheel_speed"]), h)
        if self.kinematics == "quaternion":
            att = normalize(att)
        else:
            att, euler_set = euler.switch_if_needed(att, euler_set, self.euler_tolerance)
        charge = s["charge_c"] + jnp.sum(self.torquers.current_a(m_mean)) * h
        return {**s, "att": att, "euler_set": euler_set, "w": w, "wheel_speed": speed,
                "m_act": m_end, "charge_c": charge, "step": s["step"] + 1}

    def current_inertia(self, s):
        if not self.deployable:
            return self.inertia[0], self.inertia_inv[0]
        k = jnp.where(s["deployed"], 1, 0)
        return self.inertia[k], self.inertia_inv[k]

    def outputs(self, s, eph):
        t = s["step"] * self.step_s
        env = self.environment(eph, t)
        A = self.attitude(s["att"], s["euler_set"])
        out = self.torques(A, s["w"], env, s["m_act"], self.current_inertia(s)[0],
                           s["deployed"])
        r = s["readings"]
        out.update({"q_bn": self.quaternion(s), "w_bn_body": s["w"], "b_meas": r["b_meas"],
                    "m_cmd": s["m_cmd"], "m_act": s["m_act"], "deployed": s["deployed"],
                    "charge_c": s["charge_c"]})
        if "illumination" in env:
            out["illumination"] = env["illumination"]
        for name in ("sun_meas", "sun_valid", "nadir_meas", "nadir_valid", "w_meas"):
            if name in r:
                out[name] = r[name]
        if self.sun_sensors is not None:
            out["sun_body"] = A @ env["sun_eci"]
        if self.horizon is not None:
            out["nadir_body"] = -(A @ env["r_eci"]) / jnp.linalg.norm(env["r_eci"])
        if self.wheels is not None:
            out["wheel_speed"] = s["wheel_speed"]
            out["wheel_torque"] = self.wheels.applied_torque(s["wheel_cmd"], s["wheel_speed"])
            out["torque_wheels"] = -(out["wheel_torque"] @ self.wheels.axes_body)
        if self.kinematics != "quaternion":
            out["euler_angles"], out["euler_set"] = s["att"], s["euler_set"]
        if hasattr(self.controller, "estimates"):
            out.update(self.controller.estimates(s["fsw"]))
        if "v_eci" in env:
            out["r_eci"], out["v_eci"] = env["r_eci"], env["v_eci"]
        return out

    def segment(self, state, eph, n_log: int):
        """n_log logging intervals; the log is taken at the start of each interval, after its
        sensors and flight software, so that a logged command is the one acting from that
        instant on. Returns (state, log)."""

        def step(_, s):
            return self.propagate(self.before_step(s, eph), eph)

        def interval(s, _):
            s = self.before_step(s, eph)
            out = self.outputs(s, eph)
            s = self.propagate(s, eph)
            return jax.lax.fori_loop(1, self.steps_per_log, step, s), out

        return jax.lax.scan(interval, state, None, length=n_log)

    def needed_ephemeris(self):
        # v_eci is logged with r_eci for the orbit-frame (pointing) metrics
        keys = {"b_eci", "r_eci", "v_eci"} | set(getattr(self.controller, "ONBOARD_REFERENCES", ()))
        if "drag" in self.disturbances:
            keys |= {"v_rel_eci", "density"}
        if "srp" in self.disturbances or self.sun_sensors is not None:
            keys |= {"sun_eci", "illumination"}
        return sorted(keys)


def duration_s(scenario: Scenario) -> float:
    sim = scenario.simulation
    if sim.duration_s is not None:
        return sim.duration_s
    return sim.duration_orbits * orbital_period_s(scenario)


def orbital_period_s(scenario: Scenario) -> float:
    orb = scenario.orbit
    if orb.model == "sgp4":
        from adcskit.ephemeris.orbit import parse_tle

        return 2 * math.pi / (parse_tle(orb.tle_line1, orb.tle_line2).no_kozai / 60.0)
    from adcskit.ephemeris.table import kepler_elements

    return kepler_elements(orb).period_s


@dataclass(frozen=True)
class Prepared:
    """A scenario made ready for the loop: model, ephemeris and the log grid."""

    scenario: Scenario
    model: LoopModel
    eph: dict
    n_log: int  # logged samples, t = 0 included
    segment_logs: int
    n_segments: int


def prepare(scenario, segment_s: float = 600.0) -> Prepared:
    from adcskit.assemble import build_model

    scenario = load_scenario(scenario)
    model = build_model(scenario)
    T = duration_s(scenario)
    dt_log = scenario.simulation.log_interval_s
    n_log = int(math.floor(T / dt_log + 1e-9)) + 1
    seg = max(1, min(n_log, round(segment_s / dt_log)))
    n_segments = math.ceil(n_log / seg)
    # the ephemeris covers every padded interval of the last segment
    arrays = _loop_ephemeris(scenario, n_segments * seg * dt_log, tuple(model.needed_ephemeris()))
    model, eph = model.with_ephemeris(arrays)
    return Prepared(scenario, model, eph, n_log, seg, n_segments)


_EPHEMERIS: dict = {}


def _loop_ephemeris(scenario, duration: float, keys: tuple) -> dict:
    """The loop's ephemeris arrays, kept for the last few scenarios with the same orbit,
    epoch and environment (the chunks of a campaign build it once)."""
    key = (_ephemeris_key(scenario), duration, keys)
    if key not in _EPHEMERIS:
        if len(_EPHEMERIS) >= 4:
            _EPHEMERIS.pop(next(iter(_EPHEMERIS)))
        _EPHEMERIS[key] = _ephemeris_arrays(scenario, duration, keys)
    return _EPHEMERIS[key]


def _ephemeris_arrays(scenario, duration: float, keys: tuple) -> dict:
    eph = build_ephemeris(scenario, duration).loop_arrays()
    return {k: eph[k] for k in keys}


@functools.cache
def _segment_fn(n_log, in_axes=None):
    """The jitted segment of ``n_log`` intervals; vmapped with ``in_axes`` (model, state,
    ephemeris) for a batch. One function object per signature, so that compilations are
    reused (see ``_compiled``)."""
    def segment(model, state, eph):
        return model.segment(state, eph, n_log)

    if in_axes is None:
        return jax.jit(segment)
    model_axis, eph_axis = in_axes

    def batch(model, state, eph):
        # the runs of a batch step in lockstep: one step counter for all, so that the
        # multi-rate schedule stays a branch (lax.cond) and is not turned into a select
        axes = {k: None if k == "step" else 0 for k in state}
        return jax.vmap(segment, in_axes=(model_axis, axes, eph_axis), out_axes=(axes, 0))(
            model, state, eph)

    return jax.jit(batch)


_COMPILED: dict = {}


def _compiled(segment, *args):
    """Ahead-of-time compilation of ``segment`` for these arguments, cached on the function
    and the arguments' structure, shapes and dtypes (campaign chunks compile once)."""
    leaves, tree = jax.tree_util.tree_flatten(args)
    key = (segment, tree, tuple((jnp.shape(x), jnp.result_type(x)) for x in leaves))
    if key not in _COMPILED:
        _COMPILED[key] = segment.lower(*args).compile()
    return _COMPILED[key]


def _execute(prep: Prepared, state, segment, progress=None):
    """Run all segments; returns (final state, logs trimmed to n_log, compile_s, wall_s).

    ``progress(done, total)`` is called after each segment."""
    t0 = time.perf_counter()
    compiled = _compiled(segment, prep.model, state, prep.eph)
    compile_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    chunks = []
    for k in range(prep.n_segments):
        state, log = compiled(prep.model, state, prep.eph)
        chunks.append(log)
        if progress is not None:
            jax.block_until_ready(state)
            progress(k + 1, prep.n_segments)
    jax.block_until_ready(state)
    wall_s = time.perf_counter() - t1
    axis = 1 if jnp.ndim(state["w"]) == 2 else 0  # a batch: (run, time, ...)
    logs = {k: np.concatenate([np.asarray(c[k]) for c in chunks], axis=axis) for k in chunks[0]}
    logs = {k: (v[:, : prep.n_log] if axis else v[: prep.n_log]) for k, v in logs.items()}
    return state, logs, compile_s, wall_s


def run(scenario, seed: int | None = None, progress=None):
    """Simulate one scenario (its dispersions drawn from ``seed``, default
    ``simulation.seed``); returns an ``xarray.Dataset`` (see ``adcskit.results``)."""
    from adcskit.assemble import initial_state
    from adcskit.results.dataset import make_dataset

    prep = prepare(realise(load_scenario(scenario), seed))
    seed = prep.scenario.simulation.seed
    state = initial_state(prep.model, prep.scenario, jax.random.PRNGKey(seed))
    _, logs, compile_s, wall_s = _execute(prep, state, _segment_fn(prep.segment_logs), progress)
    return make_dataset(prep, logs, compile_s=compile_s, wall_s=wall_s, seeds=None)


def _ephemeris_key(sc: Scenario) -> str:
    """What the ephemeris stage depends on: runs with equal keys share one ephemeris."""
    return "|".join([str(sc.epoch_utc), sc.orbit.model_dump_json(),
                     sc.environment.model_dump_json(), sc.fsw.onboard.model_dump_json(),
                     sc.simulation.model_dump_json(exclude={"seed"})])


def _stack(trees):
    """One pytree with a leading run axis (stacked in numpy: thousands of small leaves)."""
    return jax.tree_util.tree_map(lambda *x: jnp.asarray(np.stack([np.asarray(a) for a in x])),
                                  *trees)


def run_batch(scenario, seeds, progress=None):
    """Run ``seed`` of the scenario for each seed (its dispersions drawn from it, see
    ``realise``) under ``jax.vmap``; a Dataset with a ``run`` dimension. Runs whose draws
    leave the model alone share it; runs with equal orbit, epoch and environment share one
    ephemeris, otherwise each run has its own."""
    from adcskit.assemble import build_model, initial_state
    from adcskit.results.dataset import make_dataset

    base = load_scenario(scenario)
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("run_batch: no seeds; expected one or more")
    runs = [realise(base, s) for s in seeds]
    prep = prepare(runs[0])
    shared_model = not base.dispersions
    models = [prep.model] if shared_model else [
        dataclasses.replace(build_model(sc), eph_layout=prep.model.eph_layout) for sc in runs]
    structure = jax.tree_util.tree_structure(models[0])
    for sc, m in zip(runs, models, strict=False):
        if jax.tree_util.tree_structure(m) != structure:
            raise ValueError(f"dispersions: run {sc.simulation.seed} changes the structure of "
                             "the loop (a switch or an array size), not only its values; "
                             "expected dispersions of numeric values")
    keys = {_ephemeris_key(sc) for sc in runs}
    if len(keys) == 1:
        eph, eph_axis = prep.eph, None
    else:
        duration = prep.n_segments * prep.segment_logs * prep.scenario.simulation.log_interval_s
        layout_keys = tuple(key for key, _, _ in prep.model.eph_layout)
        eph = _stack([pack(_ephemeris_arrays(sc, duration, layout_keys))[0] for sc in runs])
        eph_axis = 0
    model = models[0] if shared_model else _stack(models)
    states = [initial_state(models[0 if shared_model else k], sc,
                            jax.random.PRNGKey(sc.simulation.seed)) for k, sc in enumerate(runs)]
    state = {**_stack([{k: v for k, v in st.items() if k != "step"} for st in states]),
             "step": states[0]["step"]}
    segment = _segment_fn(prep.segment_logs, (None if shared_model else 0, eph_axis))
    prep = Prepared(base, model, eph, prep.n_log, prep.segment_logs, prep.n_segments)
    _, logs, compile_s, wall_s = _execute(prep, state, segment, progress)
    return make_dataset(prep, logs, compile_s=compile_s, wall_s=wall_s, seeds=seeds)
