"""Gießelmann (2006) §7.3.1-7.3.4: Floquet stability of the magnetic LQR of Compass-1 through
the whole closed loop (the pointing results of §7.3 are rows of ``adcskit.validation``).

Published: with the gains of eq. 7.8 (q = 20000) the monodromy matrix has the eigenvalues
0.0549 +- 0.0407i, 0.0148, 0.0009, 0, 0.0001, max |.| = 0.0684; with the reduced-yaw gains
of eq. 7.9, -0.2552 +- 0.136i, ..., max |.| = 0.2892. The document builds the linear periodic
model by hand (eq. 2.70, 5.23) with the periodic dipole field of eq. 5.24.

adcskit computes the monodromy of its whole closed loop (nonlinear truth dynamics with
gravity gradient, the control law, the field along the orbit) linearised at the nadir
equilibrium by automatic differentiation through one orbit. Measured:
- eq. 7.8, tilted dipole rotating with the Earth: 0.0559 +- 0.0374i, 0.0161, 0.00105, ...;
  max 0.0672 (1.7 % from the document); with the field of eq. 5.24 itself: max 0.0707.
- eq. 7.9, tilted dipole: -0.2913 +- 0.0539i, max 0.2963 (2.4 %); eq. 5.24 field: 0.3012.
The residual differences are the document's linearisation (it drops terms of eq. 5.16 and
uses eq. 2.70 with sigma-based coefficients) against the exact Jacobian here, and the field
model: the tolerance below is 5 %, and both the full IGRF and the dipole results are stable.
"""

import numpy as np
import pytest

from adcskit.analysis.closed_loop import closed_loop_monodromy
from adcskit.scenario import scenario_from_dict
from adcskit.synthesis.floquet import multipliers


def lqr_scenario(gains, field="dipole"):
    return scenario_from_dict({
        "epoch_utc": "2005-11-14T04:09:31.75Z",
        "spacecraft": {"inertia_kg_m2": [1.98e-3, 2.10e-3, 1.88e-3]},
        "orbit": {"model": "kepler", "semi_major_axis_km": 7070.8, "eccentricity": 0.0,
                  "inclination_deg": 98.18, "raan_deg": 139.48, "arg_perigee_deg": 0.0,
                  "true_anomaly_deg": 0.0},
        "environment": {"magnetic_field": field},
        "simulation": {"step_s": 0.5, "duration_orbits": 1.0},
        "fsw": {"controller": "magnetic-lqr", "period_s": 0.5,
                "lqr": {"attitude": "ideal", "outage": False, "gains": gains}},
        "actuators": {"magnetorquer": {"max_dipole_am2": 1e4}},  # linear: no saturation
    })


@pytest.mark.parametrize("gains, published, dominant", [
    ("compass1", 0.0684, 0.0549 + 0.0407j),
    ("reduced-yaw", 0.2892, -0.2552 + 0.136j),
])
def test_floquet_multipliers_of_the_published_gains(gains, published, dominant):
    psi, period = closed_loop_monodromy(lqr_scenario(gains))
    mu = multipliers(psi)
    assert period == pytest.approx(2 * np.pi * np.sqrt(7070.8e3**3 / 3.986004418e14), abs=0.5)
    assert np.abs(mu[0]) == pytest.approx(published, rel=0.05)
    assert np.all(np.abs(mu) < 1)  # the linearised periodic system is stable
    assert np.sign(mu[0].real) == np.sign(dominant.real)
    assert abs(np.abs(mu[0].real) - abs(dominant.real)) < 0.04


def test_stable_with_the_full_igrf_field_too():
    psi, _ = closed_loop_monodromy(lqr_scenario("compass1", field="igrf"))
    assert np.abs(multipliers(psi)).max() < 0.2
