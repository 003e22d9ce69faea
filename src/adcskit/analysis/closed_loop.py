"""The monodromy of a scenario's whole closed loop (Gießelmann 2006, §5.2.4, eq. 5.33-5.41).

``closed_loop_monodromy(scenario)``: the closed loop (truth dynamics, field along the orbit,
flight software, actuators) linearised at the nadir equilibrium: the Jacobian, by forward-mode
automatic differentiation through one orbit of the simulation (``adcskit.simulate.advance``),
of the map from x(0) = (dq_bo, dq_bo') to x(T) in the Compass-1 orbit frame. For a circular
orbit and a field that repeats every orbit this is exactly the monodromy of the linearised
periodic system; it needs no hand-derived linear model. Its multipliers come from
``adcskit.synthesis.floquet.multipliers``.
"""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from adcskit.dynamics.quaternion import (
    attitude_matrix,
    cross_matrix,
    quaternion_derivative,
    quaternion_from_matrix,
    quaternion_multiply,
)
from adcskit.ephemeris.epoch import kepler_elements
from adcskit.ephemeris.orbit import kepler_orbit
from adcskit.geometry import orbit_frame
from adcskit.scenario import load_scenario, scenario_from_dict
from adcskit.simulate import advance, prepare


def closed_loop_monodromy(scenario):
    """(Psi (6, 6), period_s) of the scenario's closed loop about the nadir equilibrium.

    The scenario's orbit must be circular Keplerian (the equilibrium is then periodic); the
    run lasts exactly one orbital period from epoch.
    """

    sc = load_scenario(scenario)
    if sc.orbit.model != "kepler" or sc.orbit.eccentricity != 0.0:
        raise ValueError("closed_loop_monodromy needs a circular 'kepler' orbit "
                         f"(orbit.model = {sc.orbit.model!r}, e = {sc.orbit.eccentricity})")
    el = kepler_elements(sc.orbit)
    T, n = el.period_s, el.mean_motion
    h = sc.simulation.step_s
    steps = round(T / h)
    data = sc.model_dump()
    data["simulation"].update(duration_s=steps * h, duration_orbits=None,
                              log_interval_s=steps * h)
    prep = prepare(scenario_from_dict(data), segment_s=steps * h)
    r, v = kepler_orbit(el, np.array([0.0, steps * h]))
    A_on = jnp.asarray(orbit_frame(r, v, "compass1"))
    q_on0 = quaternion_from_matrix(A_on[0])
    w_oi = jnp.array([0.0, -n, 0.0])  # orbit frame rate in orbit axes (eq. 2.17.c)

    def to_state(x):
        qv, qd = x[:3], x[3:]
        q_bo = jnp.concatenate([qv, jnp.sqrt(1 - qv @ qv)[None]])
        q_dot = jnp.concatenate([qd, (-(qv @ qd) / q_bo[3])[None]])
        xi = jnp.concatenate([q_bo[3] * jnp.eye(3) + cross_matrix(qv), -qv[None]], 0)
        w_bo = 2 * xi.T @ q_dot
        return quaternion_multiply(q_bo, q_on0), w_bo + attitude_matrix(q_bo) @ w_oi

    def flow(x):
        q_bn, w_bn = to_state(x)
        s = dataclasses.replace(prep.initial_state(0), att=q_bn, w=w_bn)
        s = advance(prep, s, steps)
        A_bo = attitude_matrix(s.att) @ A_on[1].T
        q_bo = quaternion_from_matrix(A_bo)
        q_dot = quaternion_derivative(q_bo, s.w - A_bo @ w_oi)
        return jnp.concatenate([q_bo[:3], q_dot[:3]])

    return jax.jit(jax.jacfwd(flow))(jnp.zeros(6)), steps * h
