"""Static Earth horizon sensor: the nadir direction in body axes (Pareschi et al. 2024, §7.1,
Table 3: FOV 33 deg, accuracy 1 deg, 30 Hz).

    n_meas = normalise(M (-A_BN r_hat) + noise),  noise ~ N(0, sigma^2) on each component

with sigma the accuracy in radians (Pareschi: band-limited white noise of power sigma^2 Ts).
Valid when the nadir lies within FOV / 2 of the boresight; otherwise the output is zero.
"""

import jax
import jax.numpy as jnp

from adcskit._linalg import mv
from adcskit._pytree import pytree_dataclass


@pytree_dataclass
class HorizonSensor:
    boresight_body: jnp.ndarray  # (3,)
    misalignment: jnp.ndarray  # (3, 3)
    cos_half_fov: float
    sigma_rad: float

    def measure(self, key, nadir_body):
        n = mv(self.misalignment, nadir_body) + self.sigma_rad * jax.random.normal(key, (3,))
        n = n / jnp.linalg.norm(n)
        valid = jnp.sum(nadir_body * self.boresight_body) >= self.cos_half_fov
        return jnp.where(valid, n, 0.0), valid
