"""Torsion-pendulum magnetorquer test of Gießelmann §4.1.3 (eq. 4.25-4.30)."""

import math

import numpy as np
import pytest
from scipy.special import ellipk

from adcskit.calculators.torsion_pendulum import (
    accuracy_budget,
    dipole_from_period,
    loop_inertia_kg_m2,
    nonlinear_period_s,
    period_s,
    stiffness_from_period,
)

J, M, B, K = 1.57e-5, 0.08062, 100e-6, 3e-6


def test_dipole_back_from_the_two_stages():
    """Stage 1 (m = 0) gives k (eq. 4.29), stage 2 gives m back (eq. 4.30, corrected)."""
    k = stiffness_from_period(J, period_s(J, 0.0, B, K))
    assert k == pytest.approx(K, rel=1e-12)
    assert dipole_from_period(J, period_s(J, M, B, K), B, k) == pytest.approx(M, rel=1e-12)


def test_printed_eq_4_30_does_not_give_the_dipole():
    T = period_s(J, M, B, K)
    printed = T**2 / (4 * math.pi**2 * J * B) - K / B
    assert abs(printed / M - 1) > 1  # orders of magnitude off: the first term is inverted


def test_nonlinear_period_is_the_elliptic_integral_without_suspension():
    """k = 0: eq. 4.25 is the plane pendulum, T = 4 sqrt(J / mB) K(sin^2(A/2)); small A
    recovers eq. 4.28."""
    for amp in (math.radians(1), math.radians(30), math.radians(90)):
        exact = 4 * math.sqrt(J / (M * B)) * ellipk(math.sin(amp / 2) ** 2)
        assert nonlinear_period_s(J, M, B, 0.0, amp) == pytest.approx(exact, rel=1e-5)
    assert nonlinear_period_s(J, M, B, K, math.radians(0.5)) == pytest.approx(
        period_s(J, M, B, K), rel=1e-4)


def test_budget_matches_a_monte_carlo_of_the_two_stage_test():
    rel = {"J": 0.01, "B": 0.02, "T": 0.002, "T0": 0.003}
    budget = accuracy_budget(J, M, B, K, rel["J"], rel["B"], rel["T"], rel["T0"])
    rng = np.random.default_rng(3)
    n = 40000
    T, T0 = budget["period_s"], budget["period_no_current_s"]
    j, b = J * (1 + rel["J"] * rng.normal(size=n)), B * (1 + rel["B"] * rng.normal(size=n))
    t, t0 = T * (1 + rel["T"] * rng.normal(size=n)), T0 * (1 + rel["T0"] * rng.normal(size=n))
    m = 4 * np.pi**2 * j / b * (1 / t**2 - 1 / t0**2)
    assert np.std(m) / M == pytest.approx(budget["relative_error"], rel=0.03)


def test_square_loop_inertia_is_m_a2_over_6():
    assert loop_inertia_kg_m2(0.02, 0.07, 0.07) == pytest.approx(0.02 * 0.07**2 / 6, rel=1e-12)


def test_wire_stiffness_is_the_shaft_torsion_formula():
    """k = G I_p / l with the polar moment I_p = pi d^4 / 32: doubling the length halves it,
    doubling the diameter multiplies it by 16."""
    from adcskit.calculators.torsion_pendulum import wire_stiffness_nm_per_rad

    k = wire_stiffness_nm_per_rad(0.3, 0.15e-3, 46e9)
    assert k == pytest.approx(46e9 * math.pi * (0.15e-3) ** 4 / 32 / 0.3, rel=1e-12)
    assert wire_stiffness_nm_per_rad(0.6) == pytest.approx(wire_stiffness_nm_per_rad(0.3) / 2)
    assert wire_stiffness_nm_per_rad(0.3, 0.3e-3) == pytest.approx(16 * k)
