"""Orbit frames and the cylindrical shadow against their definitions and a second model."""

import numpy as np

from adcskit.ephemeris.orbit import KeplerElements, kepler_orbit
from adcskit.ephemeris.sun import conical_illumination, sun_position_gcrs
from adcskit.ephemeris.time import parse_epoch, time_scales
from adcskit.geometry import in_cylindrical_shadow, orbit_frame

EL = KeplerElements(7070.8e3, 0.0018, np.radians(98.18), np.radians(214.6), 2.0, 0.5)
T = np.linspace(0, 2 * EL.period_s, 3000)
R, V = kepler_orbit(EL, T)


def test_orbit_frames_follow_their_definitions():
    r_hat = R / np.linalg.norm(R, axis=1, keepdims=True)
    h = np.cross(R, V)
    h_hat = h / np.linalg.norm(h, axis=1, keepdims=True)
    for convention, nadir_row, normal_row, normal_sign, along_sign in (
            ("compass1", 2, 1, -1.0, 1.0), ("nadir-x", 0, 2, 1.0, -1.0)):
        A = np.asarray(orbit_frame(R, V, convention))
        np.testing.assert_allclose(A @ np.swapaxes(A, 1, 2), np.broadcast_to(np.eye(3), A.shape),
                                   atol=1e-14)
        np.testing.assert_allclose(np.linalg.det(A), 1.0, atol=1e-14)  # right-handed
        np.testing.assert_allclose(A[:, nadir_row], -r_hat, atol=1e-15)
        np.testing.assert_allclose(A[:, normal_row], normal_sign * h_hat, atol=1e-14)
        # the third axis completes the triad: o1 = o2 x o3 along-track (+v), y = z x x = -v
        along = 3 - nadir_row - normal_row
        cos = along_sign * np.sum(A[:, along] * V, 1) / np.linalg.norm(V, axis=1)
        assert np.all(cos > 0.99)  # e = 0.0018: the flight-path angle stays below 0.11 deg


def test_cylindrical_shadow_against_the_conical_model():
    """The cylinder's edge lies inside the penumbra of the conical model (Montenbruck & Gill
    eq. 3.85-3.87): they disagree only on the few samples of the ~9 s penumbra crossings
    (a 4 s grid here, four crossings)."""
    ts = time_scales(parse_epoch("2005-11-14T04:09:31Z"), T)
    sun = sun_position_gcrs(ts)
    sun_hat = sun / np.linalg.norm(sun, axis=1, keepdims=True)
    eclipse = np.asarray(in_cylindrical_shadow(R, sun_hat))
    nu = conical_illumination(R, sun)
    assert eclipse.sum() > 300  # the orbit crosses the shadow
    disagree = eclipse != (nu < 0.5)
    assert disagree.sum() <= 8
    assert np.all((nu[disagree] > 0.0) & (nu[disagree] < 1.0))  # only inside the penumbra
    # the traced (JAX) form of the same test gives the same samples
    import jax.numpy as jnp

    np.testing.assert_array_equal(
        np.asarray(in_cylindrical_shadow(jnp.asarray(R), jnp.asarray(sun_hat))), eclipse)


def test_the_triad_frame_of_two_directions():
    import jax
    import jax.numpy as jnp

    from adcskit.geometry import triad_frame

    rng = np.random.default_rng(3)
    v1, v2 = jnp.asarray(rng.normal(size=(200, 3))), jnp.asarray(rng.normal(size=(200, 3)))
    T = np.asarray(jax.jit(triad_frame)(v1, v2))
    np.testing.assert_allclose(np.swapaxes(T, -1, -2) @ T, np.broadcast_to(np.eye(3), T.shape),
                               atol=1e-15)
    np.testing.assert_allclose(np.linalg.det(T), 1.0, rtol=1e-14)  # right-handed
    np.testing.assert_array_equal(T[..., 0], v1 / jnp.linalg.norm(v1, axis=-1, keepdims=True))
    np.testing.assert_allclose(np.sum(T[..., 1] * v2, -1), 0.0, atol=1e-14)  # v2 in t1-t3
    np.testing.assert_array_equal(jax.vmap(triad_frame)(v1, v2), T)  # one pair at a time
    e1, e2, e3 = np.eye(3)
    np.testing.assert_array_equal(triad_frame(jnp.asarray(e3), jnp.asarray(e1)),
                                  np.stack([e3, e2, -e1], -1))
