"""Rate gyro with angle random walk and a drifting bias.

    w_meas(k) = w(k) + b(k) + (ARW / sqrt(Ts)) nu(k)
    b(k+1)    = exp(-Ts/tau) b(k) + sigma_b sqrt(1 - exp(-2 Ts/tau)) nu'(k)

ARW in rad/sqrt(s) (datasheets: deg/sqrt(h), divide by 60 and convert), the bias a first-order
Gauss-Markov process of steady-state standard deviation sigma_b (the bias instability) and
correlation time tau, starting from the fixed bias b0.
"""

import jax
import jax.numpy as jnp

from adcskit._linalg import mv
from adcskit._pytree import pytree_dataclass


@pytree_dataclass
class Gyro:
    misalignment: jnp.ndarray  # (3, 3)
    arw_rad_per_sqrt_s: float
    bias_instability_rad_s: float
    bias_correlation_s: float
    initial_bias_rad_s: jnp.ndarray  # (3,)
    sample_time_s: float

    def init_bias(self):
        return self.initial_bias_rad_s

    def measure(self, key, w_body, bias):
        k1, k2 = jax.random.split(key)
        sigma_w = self.arw_rad_per_sqrt_s / jnp.sqrt(self.sample_time_s)
        w = mv(self.misalignment, w_body) + bias + sigma_w * jax.random.normal(k1, (3,))
        a = jnp.exp(-self.sample_time_s / self.bias_correlation_s)
        bias_next = a * bias + self.bias_instability_rad_s * jnp.sqrt(1 - a * a) * \
            jax.random.normal(k2, (3,))
        return w, bias_next
