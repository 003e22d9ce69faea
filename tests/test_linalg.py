"""adcskit._linalg's vector helpers against their definitions, bit for bit."""

import jax
import jax.numpy as jnp
import numpy as np

from adcskit._linalg import unit, vee

RNG = np.random.default_rng(7)
V = jnp.asarray(RNG.normal(size=(500, 3)) * RNG.uniform(1e-6, 1e7, size=(500, 1)))


def test_unit_is_a_true_division_by_the_norm_along_the_last_axis():
    def one(v):  # the flight software's copies: one vector, its norm, a guarded division
        n = jnp.linalg.norm(v)
        return v / jnp.where(n > 0, n, 1.0)

    expected = jax.jit(jax.vmap(one))(V)
    for got in (jax.jit(unit)(V), jax.jit(jax.vmap(unit))(V), unit(V)):
        np.testing.assert_array_equal(got, expected)
    np.testing.assert_allclose(np.linalg.norm(expected, axis=-1), 1.0, rtol=1e-15)
    np.testing.assert_array_equal(unit(jnp.zeros((2, 3))), 0.0)  # zero stays zero, no NaN


def test_vee_inverts_the_cross_product_matrix():
    w = RNG.normal(size=(4, 3))
    W = np.zeros((4, 3, 3))
    W[:, 0, 1], W[:, 0, 2], W[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
    W -= np.swapaxes(W, -1, -2)
    np.testing.assert_array_equal(vee(jnp.asarray(W)), w)
    np.testing.assert_array_equal(vee(jnp.asarray(W[0])), w[0])  # one matrix
    np.testing.assert_array_equal(jax.vmap(vee)(jnp.asarray(W)), w)
