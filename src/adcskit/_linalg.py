"""Small dense algebra written elementwise.

On the CPU, XLA hands each ``dot`` to a library call that costs more than the 9 multiply-adds
of a 3x3 matrix-vector product; written as a broadcast and a sum it fuses with the ops
around it. Same values to rounding.
"""

import jax.numpy as jnp


def mv(A, x):
    """A x for (..., n, m) @ (..., m)."""
    return jnp.sum(A * jnp.expand_dims(x, -2), -1)


def mm(A, B):
    """A B for (..., n, k) @ (..., k, m)."""
    return jnp.sum(jnp.expand_dims(A, -1) * jnp.expand_dims(B, -3), -2)


def vee(W):
    """[.]^V for (..., 3, 3): the vector of a skew-symmetric matrix, inverse of [. x]."""
    return jnp.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], -1)
