"""Controller gains for a spacecraft that gives none: computed from its own inertia, orbit,
field and torquers, never inherited from a published mission.

- ``bdot_gain``: the largest B-dot gain that keeps the coils out of saturation at the design
  rate, C = -m_max / (w_ref |B|_max) (Gießelmann 2006, eq. 7.3), with m_max the weakest coil,
  |B|_max = 2 B0 (R_E / r_p)^3 the dipole's polar field at perigee (eq. 3.6) and w_ref the
  larger of the initial body rate and 2 n (the rate at which the field turns in an orbit, so
  that a scenario starting at rest still gets a finite gain).
- ``lqr_gain``: the magnetic LQR of Gießelmann (2006) §5.2 synthesised for this inertia and
  orbit: the plant F (eq. 2.70 with physical signs), the orbit-averaged dipole input G_avg
  (eq. 5.42), Q (eq. 5.44) with the document's tuning q = 20000, k1 = 0.001, k2 = 1e-5, and
  K = G_avg^T P from the algebraic Riccati equation (eq. 5.31-5.32). For Compass-1 this is the
  published gain (eq. 7.8) to about 0.2 % (tests/synthesis).
"""

import math

import numpy as np

from adcskit.constants import MU_EARTH, R_EARTH_IGRF
from adcskit.synthesis.lqr import (
    averaged_control_input_analytic,
    lqr_gain,
    plant_matrix,
    weighting_matrix,
)

LQR_Q, LQR_K1, LQR_K2 = 20000.0, 0.001, 1e-5  # Gießelmann 2006, §5.2.6 and eq. 7.8


def polar_field_t(b0_t: float, radius_m: float) -> float:
    """|B| of the centred dipole over a pole, 2 B0 (R_E / r)^3 (Gießelmann 2006, eq. 3.6)."""
    return 2.0 * b0_t * (R_EARTH_IGRF / radius_m) ** 3


def bdot_bound(m_max_am2: float, w_max_rad_s: float, b_max_t: float) -> float:
    """|C| <= m_max / (w_max B_max) [A m^2 s/T]: the largest B-dot gain whose dipole
    C |dB/dt| <= C w |B| stays within the coils' limit (Gießelmann 2006, eq. 7.3)."""
    return m_max_am2 / (w_max_rad_s * b_max_t)


def bdot_gain(max_dipole_am2, initial_rate_rad_s: float, mean_motion_rad_s: float,
              b0_t: float, perigee_radius_m: float) -> float:
    """C [A m^2 s/T], negative: -min(m_max) / (max(|w_0|, 2 n) |B|_max) (eq. 7.3), the bound
    at the larger of the initial rate and twice the orbit rate and at the polar field."""
    m_max = float(np.min(np.atleast_1d(max_dipole_am2)))
    w_ref = max(float(initial_rate_rad_s), 2.0 * mean_motion_rad_s)
    return -bdot_bound(m_max, w_ref, polar_field_t(b0_t, perigee_radius_m))


def normalised_bdot_gain(mean_motion_rad_s: float, xi_rad: float,
                         inertia_min_kg_m2: float) -> float:
    """k_w = 2 n (1 + sin xi) I_min [kg m^2/s] of the normalised B-dot, xi the orbit's
    inclination to the magnetic equator (Pareschi et al. 2024, eq. 36)."""
    return 2.0 * mean_motion_rad_s * (1.0 + math.sin(xi_rad)) * inertia_min_kg_m2


def lqr_gain_for(inertia_diagonal_kg_m2, semi_major_axis_m: float,
                 magnetic_inclination_rad: float, b0_t: float, q: float = LQR_Q,
                 k1: float = LQR_K1, k2: float = LQR_K2) -> np.ndarray:
    """K (3, 6) of u = -K x for the principal inertia (roll, pitch, yaw = body 1, 2, 3 on the
    Compass-1 orbit frame), eq. 5.31-5.44, with the state weight Q(q, k1, k2) of eq. 5.44."""
    w0 = math.sqrt(MU_EARTH / semi_major_axis_m**3)
    F = plant_matrix(inertia_diagonal_kg_m2, w0)
    G_avg = averaged_control_input_analytic(inertia_diagonal_kg_m2, semi_major_axis_m,
                                            magnetic_inclination_rad, b0_t)
    K, _ = lqr_gain(F, G_avg, weighting_matrix(q, k1, k2))
    return K
