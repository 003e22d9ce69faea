"""The attitude loop: truth dynamics, environment, sensors, flight software and actuators.

One compiled program per scenario shape. Time advances by an integer step counter n
(t = n h): the flight software runs when n is a multiple of its period in steps and its
command is held in between (multi-rate by integer counts, never by float time comparisons).
The loop is ``lax.scan`` over logging intervals around an inner ``lax.fori_loop`` over RK4
steps; only the decimated log leaves the loop. Long runs go in segments so that a progress
bar can follow them; the segments share one compiled function.
"""

import math
import time
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from adcskit._pytree import pytree_dataclass, static
from adcskit.actuators.magnetorquer import Magnetorquers, magnetic_torque
from adcskit.disturbances.gravity_gradient import gravity_gradient_torque
from adcskit.dynamics.quaternion import attitude_matrix, normalize
from adcskit.dynamics.rigid_body import attitude_derivative, rk4_step
from adcskit.ephemeris.table import build_ephemeris, interpolate
from adcskit.fsw.bdot import BDotController, StateVariableFilter
from adcskit.scenario import Scenario, load_scenario

LOG_SIGNALS = {
    # name: (unit, description)
    "q_bn": ("1", "attitude quaternion of A_BN, scalar last"),
    "w_bn_body": ("rad/s", "body angular rate w.r.t. inertial, body axes"),
    "b_body": ("T", "true geomagnetic field, body axes"),
    "b_meas": ("T", "magnetometer measurement, body axes"),
    "m_cmd": ("A m^2", "commanded (saturated) magnetic dipole, body axes"),
    "torque_control": ("N m", "magnetic control torque m x B, body axes"),
    "torque_gravity_gradient": ("N m", "gravity-gradient torque, body axes"),
}


@pytree_dataclass
class LoopModel:
    """Everything the compiled loop needs besides the ephemeris arrays and the state."""

    inertia: jnp.ndarray
    inertia_inv: jnp.ndarray
    controller: BDotController | None
    torquers: Magnetorquers
    step_s: float = static()
    ephemeris_step_s: float = static()
    fsw_period_steps: int = static()
    steps_per_log: int = static()
    gravity_gradient: bool = static(True)

    def environment(self, eph, t):
        return interpolate(eph, self.ephemeris_step_s, t)

    def torques(self, q, env, m_cmd):
        A = attitude_matrix(q)
        b_body = A @ env["b_eci"]
        tau_c = magnetic_torque(m_cmd, b_body)
        tau_gg = (
            gravity_gradient_torque(self.inertia, A @ env["r_eci"])
            if self.gravity_gradient else jnp.zeros(3)
        )
        return {"b_body": b_body, "torque_control": tau_c, "torque_gravity_gradient": tau_gg}

    def flight_software(self, state, eph):
        t = state["step"] * self.step_s
        env = self.environment(eph, t)
        b_meas = attitude_matrix(state["q"]) @ env["b_eci"]  # ideal magnetometer
        if self.controller is None:
            return {**state, "b_meas": b_meas}
        fsw, m_req = self.controller.step(state["fsw"], b_meas)
        return {**state, "fsw": fsw, "m_cmd": self.torquers.command(m_req), "b_meas": b_meas}

    def run_flight_software_if_due(self, state, eph):
        return jax.lax.cond(
            state["step"] % self.fsw_period_steps == 0,
            lambda s: self.flight_software(s, eph), lambda s: s, state,
        )

    def propagate(self, state, eph):
        """One RK4 step of the truth dynamics with the held command."""
        t0 = state["step"] * self.step_s
        m_cmd = state["m_cmd"]

        def f(t, x):
            q, w = x
            tq = self.torques(q, self.environment(eph, t), m_cmd)
            tau = tq["torque_control"] + tq["torque_gravity_gradient"]
            return attitude_derivative(self.inertia, self.inertia_inv, q, w, tau)

        q, w = rk4_step(f, t0, (state["q"], state["w"]), self.step_s)
        return {**state, "q": normalize(q), "w": w, "step": state["step"] + 1}

    def outputs(self, state, eph):
        env = self.environment(eph, state["step"] * self.step_s)
        tq = self.torques(state["q"], env, state["m_cmd"])
        return {"q_bn": state["q"], "w_bn_body": state["w"], "b_meas": state["b_meas"],
                "m_cmd": state["m_cmd"], **tq}

    def segment(self, state, eph, n_log: int):
        """n_log logging intervals. Each step runs the flight software when it is due, then
        RK4; the log is taken at the start of each interval, after its flight software, so
        that a logged command is the one acting from that instant on. Returns (state, log)."""

        def step(_, s):
            return self.propagate(self.run_flight_software_if_due(s, eph), eph)

        def interval(s, _):
            s = self.run_flight_software_if_due(s, eph)
            out = self.outputs(s, eph)
            s = self.propagate(s, eph)
            return jax.lax.fori_loop(1, self.steps_per_log, step, s), out

        return jax.lax.scan(interval, state, None, length=n_log)


def initial_state(model: LoopModel, scenario: Scenario, key):
    ini = scenario.initial
    return {
        "q": jnp.asarray(ini.q_bn, float), "w": jnp.asarray(ini.w_bn_body_rad_s, float),
        "fsw": model.controller.init() if model.controller is not None else {},
        "m_cmd": jnp.zeros(3), "b_meas": jnp.zeros(3), "step": jnp.zeros((), jnp.int64),
        "key": key,
    }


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


def build_model(scenario: Scenario) -> LoopModel:
    sim, fsw = scenario.simulation, scenario.fsw
    period_steps = round(fsw.period_s / sim.step_s)
    controller = None
    if fsw.controller == "bdot":
        b = fsw.bdot
        controller = BDotController(
            gain=b.gain,
            filter=StateVariableFilter(b.cutoff_rad_s, fsw.period_s, b.discretisation),
            engage_delay_samples=math.ceil(b.engage_delay_s / fsw.period_s - 1e-9),
        )
    mtq = scenario.actuators.magnetorquer
    I = jnp.asarray(scenario.inertia)
    return LoopModel(
        inertia=I, inertia_inv=jnp.linalg.inv(I), controller=controller,
        torquers=Magnetorquers(jnp.full(3, mtq.max_dipole_am2), mtq.saturation),
        step_s=sim.step_s, ephemeris_step_s=sim.ephemeris_step_s,
        fsw_period_steps=period_steps, steps_per_log=round(sim.log_interval_s / sim.step_s),
        gravity_gradient=scenario.environment.gravity_gradient,
    )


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
    scenario = load_scenario(scenario)
    model = build_model(scenario)
    T = duration_s(scenario)
    dt_log = scenario.simulation.log_interval_s
    n_log = int(math.floor(T / dt_log + 1e-9)) + 1
    seg = max(1, min(n_log, round(segment_s / dt_log)))
    n_segments = math.ceil(n_log / seg)
    # the ephemeris covers every padded interval of the last segment
    eph = build_ephemeris(scenario, n_segments * seg * dt_log).loop_arrays()
    needed = ("b_eci", "r_eci")
    return Prepared(scenario, model, {k: eph[k] for k in needed}, n_log, seg, n_segments)


def _segment_fn(n_log):
    return jax.jit(lambda model, state, eph: model.segment(state, eph, n_log))


def _execute(prep: Prepared, state, segment, progress=None):
    """Run all segments; returns (final state, logs trimmed to n_log, compile_s, wall_s).

    ``progress(done, total)`` is called after each segment."""
    t0 = time.perf_counter()
    compiled = segment.lower(prep.model, state, prep.eph).compile()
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
    axis = 1 if jnp.ndim(state["step"]) == 1 else 0
    logs = {k: np.concatenate([np.asarray(c[k]) for c in chunks], axis=axis) for k in chunks[0]}
    logs = {k: (v[:, : prep.n_log] if axis else v[: prep.n_log]) for k, v in logs.items()}
    return state, logs, compile_s, wall_s


def run(scenario, seed: int | None = None, progress=None):
    """Simulate one scenario; returns an ``xarray.Dataset`` (see ``adcskit.results``)."""
    from adcskit.results.dataset import make_dataset

    prep = prepare(scenario)
    seed = prep.scenario.simulation.seed if seed is None else seed
    state = initial_state(prep.model, prep.scenario, jax.random.PRNGKey(seed))
    segment = _segment_fn(prep.segment_logs)
    _, logs, compile_s, wall_s = _execute(prep, state, segment, progress)
    return make_dataset(prep, logs, compile_s=compile_s, wall_s=wall_s, seeds=None)


def run_batch(scenario, seeds, progress=None):
    """Simulate one scenario for each seed under ``jax.vmap``; Dataset with a ``run`` dim."""
    from adcskit.results.dataset import make_dataset

    prep = prepare(scenario)
    seeds = [int(s) for s in seeds]
    keys = jax.vmap(jax.random.PRNGKey)(jnp.asarray(seeds))
    state = jax.vmap(lambda k: initial_state(prep.model, prep.scenario, k))(keys)
    n = prep.segment_logs
    segment = jax.jit(jax.vmap(lambda model, s, eph: model.segment(s, eph, n),
                               in_axes=(None, 0, None)))
    _, logs, compile_s, wall_s = _execute(prep, state, segment, progress)
    return make_dataset(prep, logs, compile_s=compile_s, wall_s=wall_s, seeds=seeds)
