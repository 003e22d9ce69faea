"""Rigid body with internal wheel momentum, and the fixed-step RK4 integrator.

Euler's equation with wheel momentum h_w in body axes (Markley & Crassidis 2014, §3.3,
eq. 3.147; Hughes 1986, ch. 3, the gyrostat; Gießelmann 2006, eq. 2.26 for h_w = 0):

    I w' = -w x (I w + h_w) + tau - h_w'

with w = w_bn_body, tau the external torque and h_w' the reaction of the wheel motors and
bearings. It is the body-axes form of the conservation of the total angular momentum: with
H = I w + h_w (body plus rotors, body axes; Markley & Crassidis §3.3) and the inertial
H_N = A_bn^T H (A_bn' = -[w x] A_bn),

    H_N' = A_bn^T tau,        w = I^-1 (A_bn H_N - h_w),

so internal torques, whatever they are, leave H_N unchanged. The loop integrates this
momentum form (``momentum_body_rate``, ``inertial_momentum``) together with the kinematics
(``adcskit.dynamics.quaternion`` or ``euler``): without external torque H_N' = 0 exactly and
the total momentum is kept to round-off, where the rate form keeps it only to RK4's
truncation error. Pareschi et al. (2024, eq. 32: I w' = -h_w' without external torque) leave
out the wheels' gyroscopic torque -w x h_w, a plant that does not conserve body plus wheel
momentum; the loop integrates it in the rate form (``angular_acceleration`` with h_w = 0 and
h_w' kept) as ``dynamics.wheel_gyroscopic = false``.
"""

import jax
import jax.numpy as jnp

from adcskit._linalg import mv
from adcskit.dynamics.quaternion import quaternion_derivative


def angular_acceleration(inertia, inertia_inv, w, torque, h_wheel=0.0, h_wheel_dot=0.0):
    """w' = I^-1 (-w x (I w + h_w) + tau - h_w')."""
    h_total = mv(inertia, w) + h_wheel
    return mv(inertia_inv, -jnp.cross(w, h_total) + torque - h_wheel_dot)


def inertial_momentum(inertia, A_bn, w, h_wheel=0.0):
    """H_N = A_bn^T (I w + h_w): body plus wheels, inertial axes [N m s]."""
    return mv(A_bn.T, mv(inertia, w) + h_wheel)


def momentum_body_rate(inertia_inv, A_bn, h_inertial, h_wheel=0.0):
    """w = I^-1 (A_bn H_N - h_w): the body rate that carries the total momentum H_N."""
    return mv(inertia_inv, mv(A_bn, h_inertial) - h_wheel)


def attitude_derivative(inertia, inertia_inv, q, w, torque, h_wheel=0.0, h_wheel_dot=0.0):
    """(q', w') of the rigid body."""
    return quaternion_derivative(q, w), angular_acceleration(
        inertia, inertia_inv, w, torque, h_wheel, h_wheel_dot
    )


def rk4_step(f, t, x, h):
    """Classical fourth-order Runge-Kutta step of x' = f(t, x) for a pytree x. ``f`` is
    traced once for its four stages (``jax.jit``; XLA inlines the call, so the program is the
    one of four traces: every preset bit for bit), which halves tracing the loop's step."""

    def axpy(a, dx, y):
        return jax.tree_util.tree_map(lambda yi, di: yi + a * di, y, dx)

    f = jax.jit(f)
    k1 = f(t, x)
    k2 = f(t + 0.5 * h, axpy(0.5 * h, k1, x))
    k3 = f(t + 0.5 * h, axpy(0.5 * h, k2, x))
    k4 = f(t + h, axpy(h, k3, x))
    return jax.tree_util.tree_map(
        lambda xi, a, b, c, d: xi + (h / 6.0) * (a + 2.0 * b + 2.0 * c + d), x, k1, k2, k3, k4
    )
