"""Residual magnetic dipole torque T = D x B (Gießelmann 2006, eq. 3.7; Pareschi et al. 2024,
eq. 10), D the spacecraft's parasitic dipole [A m^2] in body axes."""

import jax.numpy as jnp


def residual_dipole_torque(dipole_body_am2, b_body):
    return jnp.cross(dipole_body_am2, b_body)
