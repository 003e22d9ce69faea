"""The chi-square quantile the loop's thresholds and the consistency bands use, without
``scipy.stats``, whose import (0.6-0.9 s) was the largest single cost of a run's start."""


def chi2_quantile(p, dof):
    """F^-1(p) of the chi-square distribution with ``dof`` degrees of freedom,
    2 P^-1(dof / 2, p) with P the regularised lower incomplete gamma function (Abramowitz &
    Stegun 1964, §26.4: F(x) = P(dof / 2, x / 2)); the expression ``scipy.stats.chi2.ppf``
    evaluates, to the bit."""
    from scipy.special import gammaincinv

    return 2 * gammaincinv(dof / 2, p)
