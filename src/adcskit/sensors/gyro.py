"""Rate gyro with angle random walk and a drifting bias.

    w_meas(k) = w(k) + b(k) + (ARW / sqrt(Ts)) nu(k)
    b(k+1)    = exp(-Ts/tau) b(k) + sigma_b sqrt(1 - exp(-2 Ts/tau)) nu'(k)

ARW in rad/sqrt(s) (datasheets: deg/sqrt(h), divide by 60 and convert), the bias a first-order
Gauss-Markov process of steady-state standard deviation sigma_b (the bias instability) and
correlation time tau, starting from the fixed bias b0.
"""

import math
from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np

from adcskit._linalg import mv
from adcskit._pytree import pytree_dataclass, static
from adcskit.component import Sensor, Signal
from adcskit.constants import RAD_S_PER_DEG_H
from adcskit.sensors.noise import misalignment_matrix


@pytree_dataclass
class Gyro(Sensor):
    misalignment: jnp.ndarray  # (3, 3)
    arw_rad_per_sqrt_s: float
    bias_instability_rad_s: float
    bias_correlation_s: float
    initial_bias_rad_s: jnp.ndarray  # (3,)
    sample_time_s: float
    period_steps: int = static(1)
    phase_steps: int = static(0)

    stream: ClassVar[str] = "gyro"
    signals: ClassVar = (Signal("w_meas", "rad/s", "gyro measurement, body axes"),)

    @classmethod
    def from_config(cls, table, clock, scenario):
        """``[sensors.gyro]``: ARW deg/sqrt(h) -> rad/sqrt(s) (/ 60), bias in deg/h -> rad/s;
        the rate defaults to the flight software's."""
        rate = table.rate_hz or 1 / clock.fsw_period_s
        return cls(misalignment_matrix(np.radians(table.misalignment_deg)),
                   math.radians(table.arw_deg_per_sqrt_h) / 60.0,
                   table.bias_instability_deg_per_h * RAD_S_PER_DEG_H, table.bias_correlation_s,
                   jnp.asarray(table.initial_bias_deg_per_h) * RAD_S_PER_DEG_H, 1 / rate,
                   period_steps=clock.steps(1 / rate))

    def init(self):
        return {"w_meas": jnp.zeros(3), "gyro_bias": self.initial_bias_rad_s}

    def measure(self, state, key, truth):
        w_meas, bias = self.reading(key, truth.w_bn_body, state["gyro_bias"])
        return {"w_meas": w_meas, "gyro_bias": bias}

    def reading(self, key, w_body, bias):
        k1, k2 = jax.random.split(key)
        sigma_w = self.arw_rad_per_sqrt_s / jnp.sqrt(self.sample_time_s)
        w = mv(self.misalignment, w_body) + bias + sigma_w * jax.random.normal(k1, (3,))
        a = jnp.exp(-self.sample_time_s / self.bias_correlation_s)
        bias_next = a * bias + self.bias_instability_rad_s * jnp.sqrt(1 - a * a) * \
            jax.random.normal(k2, (3,))
        return w, bias_next
