"""Floquet analysis of periodic systems (Gießelmann 2006, §5.2.4).

A linear periodic system x' = A(t) x, A(t + T) = A(t), is asymptotically stable if and only
if every characteristic multiplier, i.e. eigenvalue of the monodromy matrix
Psi = Phi(t0 + T, t0), lies inside the unit circle (eq. 5.33-5.41).

- ``linear_monodromy(A_of_t, T)``: Phi' = A(t) Phi integrated by RK4 over one period.
- ``multipliers(Psi)``: the characteristic multipliers, largest first.

The monodromy of a scenario's whole closed loop, by automatic differentiation through the
simulation, is ``adcskit.analysis.closed_loop.closed_loop_monodromy``.
"""


import jax
import jax.numpy as jnp
import numpy as np


def linear_monodromy(A_of_t, period_s: float, steps: int = 2000):
    """Psi = Phi(T, 0) of x' = A(t) x by RK4 with ``steps`` steps (A_of_t traceable)."""
    h = period_s / steps
    n = A_of_t(0.0).shape[0]

    def step(k, Phi):
        t = k * h
        k1 = A_of_t(t) @ Phi
        k2 = A_of_t(t + h / 2) @ (Phi + h / 2 * k1)
        k3 = A_of_t(t + h / 2) @ (Phi + h / 2 * k2)
        k4 = A_of_t(t + h) @ (Phi + h * k3)
        return Phi + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    return jax.lax.fori_loop(0, steps, step, jnp.eye(n))


def multipliers(monodromy) -> np.ndarray:
    """Characteristic multipliers, largest magnitude first."""
    ev = np.linalg.eigvals(np.asarray(monodromy))
    return ev[np.argsort(-np.abs(ev))]
