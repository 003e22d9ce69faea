"""Pareschi et al. (2024) §6.5, Fig. 5: the uncontrolled microsat for three orbits.

Published (qualitative, from the figure and its discussion): SRP at numerical zero by the
spacecraft's symmetry; gravity gradient and magnetic torques dominant; drag some orders of
magnitude smaller; the y component of the gravity-gradient torque almost null because I_x and
I_z are close. The document prints no torque values (and no residual dipole), so the test holds
adcskit to these statements with the magnitudes measured here: GG 2.9e-5 N m, magnetic
8.0e-6 N m (our D = 0.1 A m^2 per axis), drag 4.5e-11 N m, SRP 5e-22 N m.
"""

import numpy as np
import pytest

from adcskit.validation import run_preset as run
from adcskit.validation import summary_of


@pytest.fixture(scope="module")
def ds():
    return run("microsat-disturbances")


def test_disturbance_ranking_of_section_6_5(ds):
    d = summary_of("microsat-disturbances")["disturbance_max_nm"]
    assert set(d) == {"gravity_gradient", "drag", "srp", "magnetic"}
    assert d["srp"] < 1e-18  # numerical zero (symmetric facets)
    assert min(d["gravity_gradient"], d["magnetic"]) > 1e3 * d["drag"]
    assert d["drag"] > 0
    assert 1e-6 < d["gravity_gradient"] < 1e-4  # 3 mu/r^3 (I_z - I_y) scale: 2e-5 N m


def test_gravity_gradient_y_component_is_small(ds):
    gg = np.abs(ds["torque_gravity_gradient"].values).max(axis=0)
    # |T_y| ~ 3 mu/R^3 (I_x - I_z) c1 c3 with I_x - I_z = -0.217 vs I_z - I_y = 15.4
    assert gg[1] < 0.05 * min(gg[0], gg[2])


def test_run_stays_in_euler_angles_and_three_orbits(ds):
    period = 2 * np.pi * np.sqrt(6851e3**3 / 3.986004418e14)
    assert ds["time"].values[-1] == pytest.approx(3 * period, abs=10.0)
    assert np.isfinite(ds["euler_angles"].values).all()
