"""The rows of ``adcskit validate``: every published result of the two documents against the
run of its preset. A row that reaches the published value passes; one that does not is
``differs`` with its reason (docs/validation.md) and must stay inside the range adcskit
measures today; ``fail`` is a regression."""

import pytest

from adcskit.validation import KINDS, ROWS, about, printed, run_preset


@pytest.mark.parametrize("row", ROWS, ids=[r.id for r in ROWS])
def test_row(row):
    result = row.evaluate()
    assert result["status"] != "fail", result
    if result["status"] == "differs":
        assert row.reason, "a row that differs names its reason"


def test_every_row_names_a_published_value_and_a_tolerance():
    assert len({r.id for r in ROWS}) == len(ROWS)
    for r in ROWS:
        assert r.published and r.tolerance.text and r.source and r.kind in KINDS


def test_design_rows_simulate_nothing():
    before = run_preset.cache_info().currsize
    for r in ROWS:
        if r.kind == "design":
            r.evaluate()
    assert run_preset.cache_info().currsize == before


def test_the_rule_reads_the_printed_digits():
    assert printed("3409.4").accept(3409.449) and not printed("3409.4").accept(3409.451)
    assert printed("5.95e-7").accept(5.9549e-7) and not printed("5.95e-7").accept(5.9551e-7)
    assert printed("80.62").text == "±0.005 (printed digits)"
    assert about(10).accept(12.0) and not about(10).accept(12.01)


def _row(row_id):
    return next(r for r in ROWS if r.id == row_id)


def test_magnetometer_mean_names_what_is_known_of_its_noise():
    """Pareschi §7.2 does say how the noise was set (N_p = NSD^2), as adcskit sets it: the
    cause of the 1.46 is open, not the document's silence."""
    reason = _row("table6-magnetometer-mean").reason
    assert "N_p is the square of NSD" in reason and "does not say how" not in reason
    assert reason.startswith("unknown") and "open" in reason


def test_magnetometer_sigma_pass_says_it_is_no_evidence():
    result = _row("table6-magnetometer-sigma").evaluate()
    assert result["status"] == "pass" and "no evidence" in result["note"]


def test_lqr_inverted_compares_the_orbits_after_a_little_more_than_one():
    """§7.3.8: consistent with Fig. 7.13 'after a little more than one orbit': orbits 3-5,
    the whole orbits after it (max 20.05 deg, in orbit 3, against 14.29)."""
    result = _row("lqr-inverted").evaluate()
    assert result["adcskit"] == pytest.approx(20.052 / 14.291, rel=1e-3)
    assert result["status"] == "differs" and result["reason"].startswith("unknown")


def test_lqr_outage_mean_says_its_cause_is_unknown():
    assert _row("lqr-outage-mean").reason.startswith("unknown")


def test_the_realistic_detumble_faster_than_the_ideal_is_a_differing_row():
    """§7.2.5: the multiplexing 'delays ... insignificantly'; adcskit's realistic run is
    faster (3509 s against 3783 s), and the table says so."""
    result = _row("detumble-multiplexing-delay").evaluate()
    assert result["adcskit"] == pytest.approx(3509 / 3783, abs=5e-4)
    assert result["status"] == "differs" and "multiplexing" in result["reason"]
    assert "detumble-multiplexing-delay" in _row("detumble-realistic").note


def test_no_row_passes_by_construction_of_the_coil_driver():
    """The integrating amplifier holds U_in / R in any coil it can drive, so Fig. 4.9's 10 mA
    is no check of the model: no row counts it."""
    from adcskit.design.coil_driver import current_source_response

    _, i = current_source_response(300.0, 5e-3, gbw_hz=2e4, duration_s=0.02)
    assert i[-1, 0] == pytest.approx(0.01, rel=1e-6)
    assert not any(r.id == "coil-driver-settled" for r in ROWS)
