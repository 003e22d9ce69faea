import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from adcskit.synthesis.floquet import linear_monodromy, multipliers


def test_constant_system_multipliers_are_exp_of_eigenvalues():
    A = jnp.array([[0.0, 1.0, 0.0], [-4.0, -0.3, 0.2], [0.0, 0.1, -0.5]])
    T = 2.5
    psi = linear_monodromy(lambda t: A, T, steps=4000)
    np.testing.assert_allclose(psi, expm(np.asarray(A) * T), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(np.sort(np.abs(multipliers(psi))),
                               np.sort(np.abs(np.exp(np.linalg.eigvals(np.asarray(A)) * T))),
                               rtol=1e-10)


@pytest.mark.parametrize("a, q", [(1.0, 0.1), (2.0, 0.5), (0.5, 0.4)])
def test_mathieu_equation(a, q):
    """x'' + (a - 2 q cos 2t) x = 0, period pi: the monodromy equals scipy's independent
    integration, its determinant is 1 (Liouville: trace A = 0), and (a, q) = (1, 0.1) lies in
    the first instability tongue (|trace| > 2) while (2, 0.5) and (0.5, 0.4) are stable."""

    def A(t):
        return jnp.array([[0.0, 1.0], [-(a - 2 * q * jnp.cos(2 * t)), 0.0]])

    psi = np.asarray(linear_monodromy(A, np.pi, steps=4000))
    ref = np.column_stack([solve_ivp(lambda t, x: np.asarray(A(t)) @ x, (0, np.pi), e,
                                     rtol=1e-12, atol=1e-12).y[:, -1] for e in np.eye(2)])
    np.testing.assert_allclose(psi, ref, atol=1e-9)
    assert np.linalg.det(psi) == pytest.approx(1.0, abs=1e-10)
    unstable = abs(np.trace(psi)) > 2
    assert unstable == ((a, q) == (1.0, 0.1))
