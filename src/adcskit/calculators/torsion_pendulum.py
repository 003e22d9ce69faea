"""The torsion-pendulum magnetorquer test of Gießelmann (2006), §4.1.3.

The coil hangs on its own lead wire in a uniform field B (Helmholtz pair):
J phi'' = -k_phi phi - m B sin(phi) (eq. 4.25); for small angles the period is

    T = 2 pi sqrt(J / (k_phi + m B))                        (eq. 4.28)

Stage 1 (no current) gives the suspension stiffness k_phi = 4 pi^2 J / T_0^2 (eq. 4.29);
stage 2 gives the dipole from the period with current:

    m = (4 pi^2 J / T^2 - k_phi) / B = (4 pi^2 J / B) (1 / T^2 - 1 / T_0^2)

The thesis prints eq. 4.30 as m = T^2 / (4 pi^2 J B) - k_phi / B, whose first term is not
a dipole (its units are s^2 / (kg m^2 T)); the form above is eq. 4.28 solved for m.

Accuracy budget: with k_phi from stage 1, the relative error of m is

    dm/m = dJ/J - dB/B - 2 T0^2 / (T0^2 - T^2) dT/T + 2 T^2 / (T0^2 - T^2) dT0/T0

(first-order; independent errors add in quadrature). The period terms grow without bound as
the magnetic stiffness m B becomes small against k_phi (T -> T0).

The coil's inertia about an in-plane symmetry axis, from Table 4.3 as a thin rectangular
loop of mass M and mean sides b (across the axis) and h (along it):
J = M / (2 (b + h)) (h b^2 / 2 + b^3 / 6). The suspension's stiffness, for a round wire of
diameter d and free length l, is the torsion of a circular shaft, k_phi = G pi d^4 / (32 l)
(the thesis hangs the coil on its own 0.15 mm copper lead, Table 4.3; G of copper is
44-48 GPa in handbooks, 46 GPa taken).
"""

import math


def period_s(inertia_kg_m2, dipole_am2, field_t, stiffness_nm_per_rad=0.0):
    """T = 2 pi sqrt(J / (k_phi + m B))  (eq. 4.28)."""
    return 2 * math.pi * math.sqrt(inertia_kg_m2 / (stiffness_nm_per_rad + dipole_am2 * field_t))


def stiffness_from_period(inertia_kg_m2, period_no_current_s):
    """k_phi = 4 pi^2 J / T_0^2  (eq. 4.29)."""
    return 4 * math.pi**2 * inertia_kg_m2 / period_no_current_s**2


def dipole_from_period(inertia_kg_m2, period_s_, field_t, stiffness_nm_per_rad):
    """m = (4 pi^2 J / T^2 - k_phi) / B: eq. 4.28 solved for m (the printed eq. 4.30 inverts
    its first term, see the module docstring)."""
    return (4 * math.pi**2 * inertia_kg_m2 / period_s_**2 - stiffness_nm_per_rad) / field_t


def loop_inertia_kg_m2(mass_kg=19.20e-3, across_m=69e-3, along_m=78e-3):
    """Thin rectangular loop about the in-plane axis through its centre parallel to the
    ``along`` sides (Table 4.3: M_c = 19.20 g, b_m = 69 mm, h_m = 78 mm)."""
    per_length = mass_kg / (2 * (across_m + along_m))
    return per_length * (along_m * across_m**2 / 2 + across_m**3 / 6)


def wire_stiffness_nm_per_rad(length_m, diameter_m=0.15e-3, shear_modulus_pa=46e9):
    """k_phi = G pi d^4 / (32 l): torsion of a round wire (module docstring)."""
    return shear_modulus_pa * math.pi * diameter_m**4 / (32 * length_m)


def nonlinear_period_s(inertia_kg_m2, dipole_am2, field_t, stiffness_nm_per_rad,
                       amplitude_rad, steps=4000):
    """Period of the undamped eq. 4.25 released at rest from ``amplitude_rad``: energy
    conservation gives T = 4 int_0^A dphi / sqrt(2 (U(A) - U(phi)) / J) with
    U = k phi^2 / 2 - m B cos phi; evaluated with phi = A sin(s) to remove the root's
    singularity (midpoint rule in s)."""
    def potential(phi):
        return 0.5 * stiffness_nm_per_rad * phi**2 - dipole_am2 * field_t * math.cos(phi)

    A = amplitude_rad
    total = 0.0
    for k in range(steps):
        s = (k + 0.5) * (math.pi / 2) / steps
        phi = A * math.sin(s)
        total += A * math.cos(s) / math.sqrt(2 * (potential(A) - potential(phi)) /
                                             inertia_kg_m2)
    return 4 * total * (math.pi / 2) / steps


def accuracy_budget(inertia_kg_m2, dipole_am2, field_t, stiffness_nm_per_rad,
                    rel_inertia, rel_field, rel_period, rel_period_no_current=None):
    """Relative 1-sigma error of m from independent relative errors of J, B, T and T_0
    (module docstring); returns the periods, each term and their root sum square."""
    rel_t0 = rel_period if rel_period_no_current is None else rel_period_no_current
    T = period_s(inertia_kg_m2, dipole_am2, field_t, stiffness_nm_per_rad)
    T0 = (period_s(inertia_kg_m2, 0.0, 1.0, stiffness_nm_per_rad)
          if stiffness_nm_per_rad > 0 else math.inf)
    ratio = 0.0 if math.isinf(T0) else (T / T0) ** 2  # T^2 / T0^2
    terms = {"inertia": rel_inertia, "field": rel_field,
             "period": 2 / (1 - ratio) * rel_period,
             "period_no_current": 2 * ratio / (1 - ratio) * rel_t0}
    return {"period_s": T, "period_no_current_s": T0, "terms": terms,
            "relative_error": math.sqrt(sum(v * v for v in terms.values()))}


__all__ = ["accuracy_budget", "dipole_from_period", "loop_inertia_kg_m2",
           "nonlinear_period_s", "period_s", "stiffness_from_period",
           "wire_stiffness_nm_per_rad"]
