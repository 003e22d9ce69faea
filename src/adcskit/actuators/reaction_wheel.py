"""Reaction wheels (Pareschi et al. 2024, §9.2, Table 9: OCE RW40, 6000 rpm, 0.1 N m, speed
noise 2 rpm, 30 Hz).

Each wheel i spins about the body unit axis a_i with rotor inertia J_i; its momentum is
h_w = sum_i J_i Omega_i a_i. The motor torque tau_i (on the rotor) gives Omega_i' = tau_i / J_i
and the reaction -tau_i a_i on the body (I w' = ... - h_w'). The applied torque is the command
after a rate limiter (held per command) and saturation at tau_max, and it is zero in the
direction that would push a wheel past its maximum speed; white noise may be added. The wheel
speeds are part of the dynamics' state (a momentum-exchange device, ``spins = True``).
"""

from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np

from adcskit._pytree import pytree_dataclass
from adcskit.component import Actuator, Signal
from adcskit.constants import RAD_S_PER_RPM


@pytree_dataclass
class ReactionWheels(Actuator):
    axes_body: jnp.ndarray  # (W, 3) unit spin axes
    rotor_inertia_kg_m2: jnp.ndarray  # (W,)
    max_speed_rad_s: jnp.ndarray  # (W,)
    max_torque_nm: jnp.ndarray  # (W,)
    torque_rate_limit_nm_s: float  # 0: none
    torque_noise_nm: float
    initial_speed_rad_s: jnp.ndarray  # (W,)

    stream: ClassVar[str] = "wheels"
    command_key: ClassVar[str] = "wheel_torque"
    spins: ClassVar[bool] = True
    signals: ClassVar = (
        Signal("wheel_speed", "rad/s", "wheel speeds"),
        Signal("wheel_torque", "N m", "applied wheel motor torques"),
        Signal("torque_wheels", "N m",
               "reaction of the wheel motors on the body, -h_w', body axes"),
    )

    @classmethod
    def from_config(cls, table, clock, scenario):
        """``[actuators.wheels]``: axes normalised, speeds in rpm -> rad/s."""
        axes = np.asarray(table.axes, float)
        n = len(axes)
        speed = (np.zeros(n) if table.initial_speed_rpm is None
                 else np.asarray(table.initial_speed_rpm, float) * RAD_S_PER_RPM)
        return cls(
            jnp.asarray(axes / np.linalg.norm(axes, axis=1, keepdims=True)),
            jnp.full(n, table.rotor_inertia_kg_m2),
            jnp.full(n, table.max_speed_rpm * RAD_S_PER_RPM),
            jnp.full(n, table.max_torque_nm), table.torque_rate_limit_nm_s, table.torque_noise_nm,
            jnp.asarray(speed))

    def init(self):
        return {"wheel_cmd": jnp.zeros(self.axes_body.shape[0])}

    def command(self, state, request, key, dt):
        return {"wheel_cmd": self.torque_command(key, request, state["wheel_cmd"], dt)}

    def advance(self, state, spin, step, h):
        return state, self.applied_torque(state["wheel_cmd"], spin)

    def momentum_rate_body(self, effective):
        """h_w' in body axes from the motor torques."""
        return jnp.sum(effective[:, None] * self.axes_body, 0)

    def spin_rate(self, effective):
        return effective / self.rotor_inertia_kg_m2

    def log(self, state, truth, spin=None):
        tau = self.applied_torque(state["wheel_cmd"], spin)
        return {"wheel_speed": spin, "wheel_torque": tau, "torque_wheels": -(tau @ self.axes_body)}

    def torque_command(self, key, torque_cmd, previous_cmd, dt):
        """Rate-limited, saturated, noisy torque command, held until the next command."""
        tau = torque_cmd
        if_limit = self.torque_rate_limit_nm_s > 0
        step = self.torque_rate_limit_nm_s * dt
        tau = jnp.where(if_limit, previous_cmd + jnp.clip(tau - previous_cmd, -step, step), tau)
        tau = jnp.clip(tau, -self.max_torque_nm, self.max_torque_nm)
        return tau + self.torque_noise_nm * jax.random.normal(key, tau.shape)

    def applied_torque(self, torque_cmd, speed):
        """No further torque in the saturating direction at maximum speed."""
        blocked = ((speed >= self.max_speed_rad_s) & (torque_cmd > 0)) | (
            (speed <= -self.max_speed_rad_s) & (torque_cmd < 0))
        return jnp.where(blocked, 0.0, torque_cmd)

    def momentum_body(self, speed):
        return jnp.sum((self.rotor_inertia_kg_m2 * speed)[..., None] * self.axes_body, -2)

