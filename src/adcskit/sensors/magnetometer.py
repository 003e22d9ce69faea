"""Three-axis magnetometer (Gießelmann 2006, §4.2.3 and §7.2.4, Table 7.4; Pareschi et al.
2024, §7.2, Table 4).

    b_meas = Q_res( (1 + s) * (M b_body) + bias + p sin(2 pi t / T_p + phase) + noise
                    + K m_coils )

M the mounting misalignment, s the per-axis scale-factor error, p the periodic (thermal)
error amplitude, noise Gaussian (sigma, or sigma = NSD / sqrt(Ts)) or uniform with a peak
value, K the coupling of the torquer coils' field into the reading (zero unless the scenario
sets it; time-division multiplexing keeps the coils off while sampling), Q_res quantisation
to the resolution.
"""

import jax.numpy as jnp

from adcskit._linalg import mv
from adcskit._pytree import pytree_dataclass, static
from adcskit.sensors.noise import gaussian, quantise, uniform_peak


@pytree_dataclass
class Magnetometer:
    misalignment: jnp.ndarray  # (3, 3)
    scale_factor: jnp.ndarray  # (3,)
    bias_t: jnp.ndarray  # (3,)
    periodic_amplitude_t: jnp.ndarray  # (3,)
    periodic_period_s: float
    periodic_phase_rad: float
    noise_t: float  # sigma (gaussian) or peak (uniform)
    resolution_t: float
    coil_coupling_t_per_am2: jnp.ndarray  # (3, 3)
    noise_kind: str = static("none")  # none, gaussian (noise_t = sigma), uniform (peak)

    def measure(self, key, b_body, t, m_coils):
        b = (1.0 + self.scale_factor) * mv(self.misalignment, b_body) + self.bias_t
        b = b + self.periodic_amplitude_t * jnp.sin(
            2 * jnp.pi * t / self.periodic_period_s + self.periodic_phase_rad)
        if self.noise_kind == "gaussian":
            b = b + gaussian(key, (3,), self.noise_t)
        elif self.noise_kind == "uniform":
            b = b + uniform_peak(key, (3,), self.noise_t)
        b = b + mv(self.coil_coupling_t_per_am2, m_coils)
        return quantise(b, self.resolution_t)


def ideal_magnetometer() -> Magnetometer:
    z = jnp.zeros(3)
    return Magnetometer(jnp.eye(3), z, z, z, 1.0, 0.0, 0.0, 0.0, jnp.zeros((3, 3)), "none")
