"""Geometry shared by the truth models, the on-board models and the metrics: orbit frames, the
TRIAD frame of two directions and the cylindrical shadow. JAX (traceable, batched over leading
axes); numpy arrays go in too.

Orbit frames ``A_ON`` map inertial components to orbit-frame components (rows are the orbit
axes in the inertial frame):
- ``compass1``: o3 nadir (-r_hat), o2 = v x r / |v x r| (anti-orbit-normal), o1 = o2 x o3
  (along-track) (Gießelmann 2006, §2.1 and eq. 6.40-6.41);
- ``nadir-x``: x nadir, z orbit normal, y = z x x (Pareschi et al. 2024, §3.1 and §6.4).
"""

import jax.numpy as jnp
import numpy as np

from adcskit._linalg import unit
from adcskit.constants import R_EARTH_EQUATORIAL

ORBIT_FRAMES = ("compass1", "nadir-x")


def orbit_frame(r_eci, v_eci, convention: str = "compass1"):
    """A_ON (..., 3, 3) of the orbit frame ``convention`` (see the module docstring)."""
    if convention == "compass1":
        o3 = -r_eci / jnp.linalg.norm(r_eci, axis=-1, keepdims=True)
        n = jnp.cross(v_eci, r_eci)
        o2 = n / jnp.linalg.norm(n, axis=-1, keepdims=True)
        return jnp.stack([jnp.cross(o2, o3), o2, o3], -2)
    if convention == "nadir-x":
        x = -r_eci / jnp.linalg.norm(r_eci, axis=-1, keepdims=True)
        h = jnp.cross(r_eci, v_eci)
        z = h / jnp.linalg.norm(h, axis=-1, keepdims=True)
        return jnp.stack([x, jnp.cross(z, x), z], -2)
    raise ValueError(f"orbit frame {convention!r}: expected one of {ORBIT_FRAMES}")


def triad_frame(v1, v2):
    """(..., 3, 3) with columns t1 = v1 / |v1|, t2 = t1 x v2 / |t1 x v2|, t3 = t1 x t2
    (Gießelmann 2006, §6.2): the frame of a primary direction and a secondary one (``unit``:
    a zero vector stays zero); the guidance's frames and TRIAD's
    (``adcskit.fsw.determination.triad``)."""
    t1 = unit(v1)
    t2 = unit(jnp.cross(t1, v2))
    return jnp.stack([t1, t2, jnp.cross(t1, t2)], -1)


def in_cylindrical_shadow(r_eci, sun_hat, r_earth=R_EARTH_EQUATORIAL):
    """True in eclipse: u_sh . r_hat > 0 and |r| |u_sh x r_hat| <= R_E, u_sh = -s_hat
    (Gießelmann 2006, eq. 6.33-6.34). In numpy for numpy arrays (a whole ephemeris at once),
    else in JAX (traceable)."""
    xp = np if isinstance(r_eci, np.ndarray) and isinstance(sun_hat, np.ndarray) else jnp
    r = xp.linalg.norm(r_eci, axis=-1)
    r_hat = r_eci / r[..., None]
    u_sh = -sun_hat
    night = xp.sum(u_sh * r_hat, -1) > 0
    return night & (r * xp.linalg.norm(xp.cross(u_sh, r_hat), axis=-1) <= r_earth)
