"""The packed ephemeris table and the windows the loop reads it through."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from adcskit.ephemeris.table import (
    SMALL_BUFFER_BYTES,
    interpolate_packed,
    pack,
    window,
    window_rows,
)

STEP_S = 1.0


def _table(n=200):
    """Columns that are linear in t between grid points (so interpolation is exact) plus a
    random part: a vector, a scalar."""
    rng = np.random.default_rng(4)
    t = np.arange(n) * STEP_S
    return pack({"r": np.stack([7e6 + 3.0 * t, -2.0 * t, 0.5 * t], -1) + rng.normal(size=(n, 3)),
                 "rho": 1e-12 * (1 + 0.01 * t)})


def test_interpolation_is_linear_between_rows():
    table, layout = _table()
    for t in (0.0, 17.25, 42.999, 198.5):
        k = int(np.floor(t / STEP_S))
        frac = t / STEP_S - k
        want = np.asarray(table[k]) + frac * (np.asarray(table[k + 1]) - np.asarray(table[k]))
        got = interpolate_packed(table, layout, STEP_S, t)
        np.testing.assert_allclose(got["r"], want[:3], rtol=1e-15)
        np.testing.assert_allclose(got["rho"], want[3], rtol=1e-15)
        assert got["rho"].shape == ()


@pytest.mark.parametrize("span_s", [0.1, 1.0, 9.9, 10.0, 18.0])
def test_window_gives_the_table_values_bit_for_bit(span_s):
    """Over any [t0, t0 + span] (as the loop's blocks of steps read it, stage times
    included) the window's rows give exactly the values of the whole table."""
    table, layout = _table()
    rows = window_rows(span_s, STEP_S)
    rng = np.random.default_rng(int(span_s * 10))
    t0s = np.concatenate([[0.0, 3.0, 180.0, 200 - 1 - span_s], rng.uniform(0, 150, 20)])
    for t0 in t0s:
        win = window(table, layout, STEP_S, t0, rows)
        for t in np.concatenate([[t0, t0 + span_s], t0 + span_s * rng.uniform(size=8)]):
            a = interpolate_packed(table, layout, STEP_S, t)
            b = interpolate_packed(win, layout, STEP_S, t)
            for key in a:
                assert np.array_equal(a[key], b[key]), (t0, t, key)


def test_window_is_small_and_traceable():
    """Each key's window stays within the small-buffer size for the loop's usual block, and
    the window can be taken at a traced time."""
    table, layout = _table()
    rows = window_rows(17.0, STEP_S)
    assert 8 * 3 * rows <= SMALL_BUFFER_BYTES
    f = jax.jit(lambda t0: interpolate_packed(window(table, layout, STEP_S, t0, rows),
                                              layout, STEP_S, t0 + 5.5)["r"])
    np.testing.assert_array_equal(f(jnp.float64(20.0)),
                                  interpolate_packed(table, layout, STEP_S, 25.5)["r"])
