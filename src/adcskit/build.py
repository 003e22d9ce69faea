"""From a concrete Scenario to the loop: its registered parts, the clock, the state at t = 0.

The sensors, actuators and disturbances the scenario switches on, and the controller and
estimator it names, come from the registries (``adcskit.components``), each built from its own
table; the gains a scenario leaves out are computed by the law that uses them.
"""

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np

from adcskit._pytree import host_array
from adcskit.component import LoopClock
from adcskit.components import build_components, build_law, command_keys
from adcskit.controller import controller_needs, loop_controller
from adcskit.dynamics import euler
from adcskit.dynamics.quaternion import (
    attitude_matrix,
    quaternion_from_matrix,
    quaternion_multiply,
)
from adcskit.ephemeris.epoch import epoch_position_velocity
from adcskit.fsw.estimation import Estimated
from adcskit.geometry import orbit_frame
from adcskit.loop import LoopModel, LoopState
from adcskit.scenario import Scenario
from adcskit.scenario.common import ScenarioError
from adcskit.scenario.laws import estimate_feeds_controller
from adcskit.scenario.required import missing_required


def build_model(sc: Scenario, controller=None) -> LoopModel:
    """The loop of a concrete scenario: its registered components, the controller (the
    scenario's ``fsw.controller``, or ``controller``, an ``adcskit.Controller``), the
    estimator in front of it (``fsw.estimator``) and the schedule."""
    if controller is not None:
        missing = missing_required(sc, user_controller=True)
        if missing:
            raise ScenarioError(missing)
    clock = LoopClock.of(sc)
    parts = build_components(sc, clock)
    I_s = np.asarray(sc.inertia)
    I_d = (np.asarray(sc.spacecraft.inertia_deployed_kg_m2)
           if sc.spacecraft.inertia_deployed_kg_m2 is not None else I_s)
    inertia = np.stack([I_s, I_d])
    fsw = build_law("controller", sc, clock) if controller is None else \
        loop_controller(controller)
    estimator = build_law("estimator", sc, clock)
    if estimator is not None:
        fsw = Estimated(estimator, fsw, estimate_feeds_controller(sc))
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
    q = np.asarray(ini.q_bn or [0.0, 0.0, 0.0, 1.0], float)  # None beside euler_312_deg
    w = np.asarray(ini.w_bn_body_rad_s, float)
    relative = ini.relative_to != "inertial"
    if ini.euler_312_deg is None and not relative:
        return q, w
    A_on, w_on_o = _orbit_frame_at_epoch(sc) if relative else (np.eye(3), np.zeros(3))
    return _attitude_and_rate(np.asarray(ini.euler_312_deg or [0.0, 0.0, 0.0], float), q, w,
                              A_on, w_on_o, from_euler=ini.euler_312_deg is not None,
                              relative=relative)
