"""Magnetorquers: saturation, quantisation, rate limit, RL lag, noise, current and charge.

Command chain (at each flight-software command):
    m = quantise(limit_rate(saturate(m_req)), q) + noise
- direction-preserving saturation (Gießelmann 2006, eq. 7.6): beta = max_i |m_i| / m_max and
  m = m_req / beta when beta > 1, so that the torque keeps its direction; per-axis clipping is
  offered beside it (it turns the command when one axis saturates);
- quantisation to the driver resolution (16-bit DAC: I_max N A / (2^16 - 1) = 7.943e-7 A m^2,
  Gießelmann 2006 §7.2.4);
- rate limiter [A m^2/s] and white noise (Pareschi et al. 2024, §9.1).
Between commands the produced dipole follows the command as a first-order RL circuit,
m' = (m_cmd - m) / tau with tau = L / R(T) (Gießelmann 2006, eq. 4.31-4.32, Table 4.5), solved
exactly over each integration step; the torque of the step is that of the mean dipole. With
time-division multiplexing the coils are off for the first ``window_steps`` of each
flight-software period, while the magnetometer samples. The coil current is |m_i| / (N A) and
the charge drawn is its time integral summed over the coils (eq. 7.5). Torque T = m x B
(eq. 5.3). A scenario without ``max_dipole_am2`` has coils that nothing may command: a dipole
request is refused while the run is traced.
"""

import math
from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np

from adcskit._linalg import mv
from adcskit._pytree import host_array, pytree_dataclass, static
from adcskit.component import Actuator, Signal
from adcskit.scenario.common import ScenarioError
from adcskit.scenario.required import MAX_DIPOLE
from adcskit.sensors.noise import quantise


def saturate_direction_preserving(m_req, m_max):
    beta = jnp.max(jnp.abs(m_req) / m_max)
    safe_beta = jnp.where(beta > 1.0, beta, 1.0)  # guarded: no division by zero in either branch
    return m_req / safe_beta


def saturate_per_axis(m_req, m_max):
    return jnp.clip(m_req, -m_max, m_max)


def magnetic_torque(m_body, b_body):
    """T = m x B  (Gießelmann 2006, eq. 5.3)."""
    return jnp.cross(m_body, b_body)


@pytree_dataclass
class Magnetorquers(Actuator):
    """Three orthogonal coils along the body axes."""

    max_dipole_am2: jnp.ndarray  # (3,)
    quantisation_am2: float = 0.0
    rate_limit_am2_s: float = 0.0  # 0: none
    noise_am2: float = 0.0
    time_constant_s: float = 0.0  # 0: instantaneous
    turns_area_m2: float = 1.0  # N A of one coil, for the current
    saturation: str = static("direction-preserving")
    noisy: bool = static(False)
    lagged: bool = static(False)
    window_steps: int = static(0)  # multiplexing: coils off at the start of each FSW period
    fsw_period_steps: int = static(1)
    limited: bool = static(True)  # False: the scenario gives no max_dipole_am2

    stream: ClassVar[str] = "magnetorquers"
    command_key: ClassVar[str] = "m_req"
    signals: ClassVar = (
        Signal("m_cmd", "A m^2", "commanded magnetic dipole after the actuator model, body axes",
               ("axis",)),
        Signal("m_act", "A m^2", "dipole the coils produce (RL lag, multiplexing), body axes",
               ("axis",)),
        Signal("charge_c", "C", "charge drawn by the coils since the start (Giesselmann eq. 7.5)"),
        Signal("torque_control", "N m", "magnetic control torque m x B, body axes", ("axis",)),
    )
    ephemeris_needs: ClassVar = ("b_eci",)

    @classmethod
    def from_config(cls, table, clock, scenario):
        """``[actuators.magnetorquer]``: limits in A m^2 (one, or one per axis), the RL time
        constant in s."""
        limit = math.inf if table.max_dipole_am2 is None else table.max_dipole_am2
        return cls(  # no limit given: nothing may command the coils (see command)
            host_array(np.full(3, np.asarray(limit, float))), table.quantisation_am2,
            table.rate_limit_am2_s, table.noise_am2, table.time_constant_s,
            table.turns_area_m2 or math.inf, table.saturation,  # no N A given: no current
            noisy=table.noise_am2 > 0, lagged=table.time_constant_s > 0,
            window_steps=round(table.measurement_window_s / clock.step_s),
            fsw_period_steps=clock.fsw_period_steps, limited=table.max_dipole_am2 is not None)

    def init(self):
        z = jnp.zeros(3)
        return {"m_cmd": z, "m_act": z, "charge_c": jnp.zeros(())}

    def command(self, state, request, key, dt):
        if not self.limited:  # at trace time, before the run: a user's controller sent m_req
            raise ScenarioError(MAX_DIPOLE.message("the controller commands the coils"))
        return {**state, "m_cmd": self.dipole_command(request, key, state["m_cmd"], dt)}

    def advance(self, state, spin, step, h):
        """The coils' exact response over the step; its mean dipole acts during the step."""
        target = state["m_cmd"]
        if self.window_steps > 0:
            in_window = (step % self.fsw_period_steps) < self.window_steps
            target = jnp.where(in_window, 0.0, target)
        m_end, m_mean = self.respond(state["m_act"], target, h)
        charge = state["charge_c"] + jnp.sum(self.current_a(m_mean)) * h
        return {**state, "m_act": m_end, "charge_c": charge}, m_mean

    def torque(self, effective, truth):
        return magnetic_torque(effective, mv(truth.A_bn, truth.env["b_eci"]))

    def dipole_am2(self, state):
        return state["m_act"]

    def log(self, state, truth, spin=None):
        b_body = mv(truth.A_bn, truth.env["b_eci"])
        return {"m_cmd": state["m_cmd"], "m_act": state["m_act"], "charge_c": state["charge_c"],
                "torque_control": magnetic_torque(state["m_act"], b_body)}

    def dipole_command(self, m_req, key=None, previous=None, dt=0.0):
        """The dipole the driver commands for the request ``m_req`` (saturation, rate limit
        from ``previous``, quantisation, noise)."""
        if self.saturation == "direction-preserving":
            m = saturate_direction_preserving(m_req, self.max_dipole_am2)
        else:
            m = saturate_per_axis(m_req, self.max_dipole_am2)
        if previous is not None:
            step = self.rate_limit_am2_s * dt
            m = jnp.where(self.rate_limit_am2_s > 0,
                          previous + jnp.clip(m - previous, -step, step), m)
        m = quantise(m, self.quantisation_am2)
        if self.noisy and key is not None:
            m = m + self.noise_am2 * jax.random.normal(key, (3,))
        return m

    def respond(self, m_actual, m_cmd, dt):
        """(dipole at the end of dt, mean dipole over dt) of the exact first-order response."""
        if not self.lagged:
            return m_cmd, m_cmd
        tau = self.time_constant_s
        decay = jnp.exp(-dt / tau)
        mean = m_cmd + (m_actual - m_cmd) * (tau / dt) * (1 - decay)
        return m_cmd + (m_actual - m_cmd) * decay, mean

    def current_a(self, m_actual):
        return jnp.abs(m_actual) / self.turns_area_m2
