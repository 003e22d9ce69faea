"""Orbit (local-vertical) frames from position and velocity.

``A_on`` maps inertial components to orbit-frame components (rows are the orbit axes in ECI).
- ``compass1``: o3 nadir (-r_hat), o2 anti-orbit-normal (-h_hat), o1 = o2 x o3 (along-track)
  (Gießelmann 2006, §2.1 and eq. 6.40-6.41).
- ``nadir-x``: x nadir, z orbit normal, y = z x x (Pareschi et al. 2024, §3.1 and §6.4).
"""

import numpy as np

ORBIT_FRAMES = ("compass1", "nadir-x")


def orbit_frame(r_eci, v_eci, convention: str = "compass1"):
    """A_ON (..., 3, 3) as numpy; the definitions live in ``adcskit.fsw.onboard``."""
    from adcskit.fsw.onboard import lvlh_nadir_x
    from adcskit.fsw.onboard import orbit_frame as compass1_frame

    frames = {"compass1": compass1_frame, "nadir-x": lvlh_nadir_x}
    if convention not in frames:
        raise ValueError(f"orbit frame {convention!r}: expected one of {ORBIT_FRAMES}")
    return np.asarray(frames[convention](np.asarray(r_eci, float), np.asarray(v_eci, float)))
