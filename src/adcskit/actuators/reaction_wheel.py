"""Reaction wheels (Pareschi et al. 2024, §9.2, Table 9: OCE RW40, 6000 rpm, 0.1 N m, speed
noise 2 rpm, 30 Hz).

Each wheel i spins about the body unit axis a_i with rotor inertia J_i; its momentum is
h_w = sum_i J_i Omega_i a_i. The motor torque tau_i (on the rotor) gives Omega_i' = tau_i / J_i
and the reaction -tau_i a_i on the body (I w' = ... - h_w'). The applied torque is the command
after a rate limiter (held per command) and saturation at tau_max, and it is zero in the
direction that would push a wheel past its maximum speed; white noise may be added.
"""

import jax
import jax.numpy as jnp

from adcskit._pytree import pytree_dataclass


@pytree_dataclass
class ReactionWheels:
    axes_body: jnp.ndarray  # (W, 3) unit spin axes
    rotor_inertia_kg_m2: jnp.ndarray  # (W,)
    max_speed_rad_s: jnp.ndarray  # (W,)
    max_torque_nm: jnp.ndarray  # (W,)
    torque_rate_limit_nm_s: float  # 0: none
    torque_noise_nm: float
    speed_noise_rad_s: float

    def command(self, key, torque_cmd, previous_cmd, dt):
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

    def measure_speed(self, key, speed):
        return speed + self.speed_noise_rad_s * jax.random.normal(key, speed.shape)
