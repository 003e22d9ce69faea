"""Orbit (local-vertical) frames from position and velocity.

``A_on`` maps inertial components to orbit-frame components (rows are the orbit axes in ECI).
- ``compass1``: o3 nadir (-r_hat), o2 anti-orbit-normal (-h_hat), o1 = o2 x o3 (along-track)
  (Gießelmann 2006, §2.1 and eq. 6.40-6.41).
- ``nadir-x``: x nadir, z orbit normal, y = z x x (Pareschi et al. 2024, §3.1 and §6.4).
"""

import numpy as np

ORBIT_FRAMES = ("compass1", "nadir-x")


def orbit_frame(r_eci, v_eci, convention: str = "compass1"):
    r_hat = r_eci / np.linalg.norm(r_eci, axis=-1, keepdims=True)
    h = np.cross(r_eci, v_eci)
    h_hat = h / np.linalg.norm(h, axis=-1, keepdims=True)
    if convention == "compass1":
        o3, o2 = -r_hat, -h_hat
        o1 = np.cross(o2, o3)
    elif convention == "nadir-x":
        o1, o3 = -r_hat, h_hat
        o2 = np.cross(o3, o1)
    else:
        raise ValueError(f"orbit frame {convention!r}: expected one of {ORBIT_FRAMES}")
    return np.stack([o1, o2, o3], -2)
