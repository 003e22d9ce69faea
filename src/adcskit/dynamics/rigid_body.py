"""Rigid body with internal wheel momentum, and the fixed-step RK4 integrator.

Euler's equation with wheel momentum h_w in body axes (Markley & Crassidis 2014, eq. 3.147;
Gießelmann 2006, eq. 2.26 for h_w = 0):

    I w' = -w x (I w + h_w) + tau - h_w'

with w = w_bn_body and tau the external torque, together with the quaternion kinematics of
``adcskit.dynamics.quaternion``. Pareschi et al. (2024, eq. 32: I w' = -h_w' without external
torque) leave out the wheels' gyroscopic torque -w x h_w; the loop offers that plant as
``dynamics.wheel_gyroscopic = false``, which passes h_w = 0 with h_w' kept.
"""

import jax
import jax.numpy as jnp

from adcskit._linalg import mv
from adcskit.dynamics.quaternion import quaternion_derivative


def angular_acceleration(inertia, inertia_inv, w, torque, h_wheel=0.0, h_wheel_dot=0.0):
    """w' = I^-1 (-w x (I w + h_w) + tau - h_w')."""
    h_total = mv(inertia, w) + h_wheel
    return mv(inertia_inv, -jnp.cross(w, h_total) + torque - h_wheel_dot)


def attitude_derivative(inertia, inertia_inv, q, w, torque, h_wheel=0.0, h_wheel_dot=0.0):
    """(q', w') of the rigid body."""
    return quaternion_derivative(q, w), angular_acceleration(
        inertia, inertia_inv, w, torque, h_wheel, h_wheel_dot
    )


def rk4_step(f, t, x, h):
    """Classical fourth-order Runge-Kutta step of x' = f(t, x) for a pytree x."""

    def axpy(a, dx, y):
        return jax.tree_util.tree_map(lambda yi, di: yi + a * di, y, dx)

    k1 = f(t, x)
    k2 = f(t + 0.5 * h, axpy(0.5 * h, k1, x))
    k3 = f(t + 0.5 * h, axpy(0.5 * h, k2, x))
    k4 = f(t + h, axpy(h, k3, x))
    return jax.tree_util.tree_map(
        lambda xi, a, b, c, d: xi + (h / 6.0) * (a + 2.0 * b + 2.0 * c + d), x, k1, k2, k3, k4
    )
