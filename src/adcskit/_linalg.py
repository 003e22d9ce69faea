"""Small dense algebra written elementwise, and the vector helpers the flight software shares.

On the CPU, XLA hands each ``dot`` to a library call that costs more than the 9 multiply-adds
of a 3x3 matrix-vector product; written as a broadcast and a sum it fuses with the ops
around it. Same values to rounding.

``unit`` and ``vee`` are JAX (traceable, batched over leading axes); see their docstrings for
the copies whose bits they keep.
"""

import jax.numpy as jnp


def mv(A, x):
    """A x for (..., n, m) @ (..., m)."""
    return jnp.sum(A * jnp.expand_dims(x, -2), -1)


def mm(A, B):
    """A B for (..., n, k) @ (..., k, m)."""
    return jnp.sum(jnp.expand_dims(A, -1) * jnp.expand_dims(B, -3), -2)


def unit(v):
    """v / |v| along the last axis (a zero vector stays zero): ``v / where(n > 0, n, 1)`` with
    n = sqrt(sum(v * v)) kept as (..., 1), a true division (``v * (1 / n)`` differs in the last
    bit). In the loop, the bits of the ``_unit`` of ``fsw.guidance`` and ``fsw.modes``; not
    always of ``fsw.estimation``'s (a scalar norm, which XLA shares with the magnetometer's
    norm computed beside it), nor of numpy's ``np.linalg.norm``, which sums in another order."""
    n = jnp.linalg.norm(v, axis=-1, keepdims=True)
    return v / jnp.where(n > 0, n, 1.0)


def vee(W):
    """[.]^V (..., 3) of skew-symmetric matrices (..., 3, 3), the inverse of [. x]:
    (W32, W13, W21). Indexing only, so every copy gives the same bits."""
    return jnp.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], -1)
