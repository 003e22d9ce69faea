"""Gießelmann (2006) §7.2.3: the ideal B-dot detumble from (0.25, -0.15, 0.15) rad/s.

Published: |w_bi| < 0.005 rad/s "after little more than half an orbit period (~3500 s)",
read from Fig. 7.1 of a MATLAB/Simulink ODE45 run with IGRF-10. adcskit gives 3783 s.

Why the 8 % difference, as measured here:
- not the discretisation: the same scenario with the exact-pole filter gives 3780 s, with the
  flight software at 10 Hz 3781 s (step 0.05 s: 3781 s);
- not gravity gradient (3784 s without) nor the field's fine structure (IGRF degree 8: 3784 s);
- the field geometry along the orbit does matter: a centred dipole gives 4162 s, the original
  UWE-1 RAAN of 214.6 deg 3798 s; an independent Basilisk run of this physics with WMM2025 gave
  3940 s.
The published figure is an approximate reading (~) of a plot, and 3500 s is itself not "a little
more than half" of the 5920.8 s period; we hold the result to 10 % of it and to the document's
operational conclusion: detumbled well within the one-orbit abort timer (§7.2.5).
"""

import numpy as np
import pytest

from adcskit.validation import run_preset as run
from adcskit.validation import summary_of

PUBLISHED_S = 3500.0


@pytest.fixture(scope="module")
def ideal():
    return run("compass1-detumble-ideal")


def test_detumble_time_matches_section_7_2_3(ideal):
    s = summary_of("compass1-detumble-ideal")
    assert s["detumble_time_s"] == pytest.approx(PUBLISHED_S, rel=0.10)
    assert s["detumble_time_s"] < 5920.8  # within the one-orbit abort timer
    assert s["final_body_rate_rad_s"] < 0.005


def test_initial_rate_and_settled_currents(ideal):
    w = np.linalg.norm(ideal["w_bn_body"].values, axis=1)
    assert w[0] == pytest.approx(3.131 * 2 * np.pi / 60, abs=1e-4)  # Table 7.2: 3.131 rev/min
    # §7.2.3: after the filter settles the coil currents stay below about 12 mA, i.e.
    # |m_i| <= 0.012 A * 2.082 m^2 = 0.025 A m^2 (N A of Table 4.3), well below saturation.
    settled = ideal["time"].values > 10.0
    assert np.abs(ideal["m_cmd"].values[settled]).max() < 0.03


def test_realistic_detumble_of_section_7_2_5():
    """§7.2.5: full disturbances, hardware models and multiplexing: "again, the body rates are
    reduced to < 0.005 rad/sec after 3500 s". adcskit: 3509 s."""
    s = summary_of("compass1-detumble")
    assert s["detumble_time_s"] == pytest.approx(PUBLISHED_S, rel=0.10)
    d = s["disturbance_max_nm"]
    assert set(d) == {"gravity_gradient", "drag", "srp", "magnetic"}
    assert np.linalg.norm(s["dipole_max_am2"]) <= 0.052 * np.sqrt(3)
    assert max(s["dipole_max_am2"]) <= 0.052 + 7.943e-7


def test_worst_case_detumble_of_section_7_2_6():
    """§7.2.6: spin about the roll axis along the field: "after 4500 s the body rates are below
    0.005 rad/s", about twice as long as the arbitrary case in the document's words, and at the
    one-orbit exit |w| = 0.0025 rad/s (0.00068, -0.0020875, 0.0011837). adcskit: 4346 s and
    0.0022 rad/s (the preset aligns b1 with the field at epoch, see its header)."""
    s = summary_of("compass1-detumble-worst")
    assert s["detumble_time_s"] == pytest.approx(4500.0, rel=0.10)
    assert s["detumble_time_s"] > 3783.0  # longer than the arbitrary initial condition
    assert s["final_body_rate_rad_s"] == pytest.approx(0.0025, rel=0.25)
