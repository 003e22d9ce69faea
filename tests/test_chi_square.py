"""chi2_quantile against scipy.stats.chi2.ppf (a second implementation: its argument checks
and distribution machinery around the same special function) and two tabulated values."""

import numpy as np
import pytest
import scipy.stats

from adcskit._chi_square import chi2_quantile


def test_chi2_quantile_equals_scipy_stats_to_the_bit():
    p = np.array([1e-6, 0.001, 0.025, 0.5, 0.95, 0.975, 0.999, 0.99995])
    for dof in (1, 2, 3, 6, 40, 120, 240):
        np.testing.assert_array_equal(chi2_quantile(p, dof), scipy.stats.chi2.ppf(p, dof))


def test_chi2_quantile_tabulated_values():
    """Abramowitz & Stegun 1964, Table 26.8: chi-square with 2 dof at 0.95, 5.99146; with 6
    dof at 0.975, 14.4494."""
    assert chi2_quantile(0.95, 2) == pytest.approx(5.99146, abs=1e-5)
    assert chi2_quantile(0.975, 6) == pytest.approx(14.4494, abs=1e-4)
