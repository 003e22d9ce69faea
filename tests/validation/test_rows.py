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


def test_table6_rows_read_the_shared_noise_and_bound_the_magnetometer():
    """Pareschi §7: Table 6 is measured on the shared-noise reading (its spread ratios are a
    shared sample's); the magnetometer's level stays bounded by the text's N_p = NSD^2."""
    rows = [r for r in ROWS if r.id.startswith("table6-")]
    assert len(rows) == 6 and all("microsat-mission-shared-noise" in r.quantity for r in rows)
    for r in rows:
        result = r.evaluate()
        if r.id.startswith("table6-magnetometer"):
            assert result["status"] == "differs" and result["reason"].startswith("bounded")
            assert "N_p = NSD^2" in result["reason"]
        else:
            assert result["status"] == "pass", result


def test_lqr_inverted_compares_the_orbits_after_a_little_more_than_one():
    """§7.3.8: consistent with Fig. 7.13 'after a little more than one orbit': orbits 3-5,
    the whole orbits after it, within the rule's 20 % of the non-inverted case's maximum
    (without fused multiply-adds; with them the same run gives 1.40, which differs: the
    tumble's recovery moves with the last bits, as the row's note says)."""
    result = _row("lqr-inverted").evaluate()
    assert result["adcskit"] == pytest.approx(1.0, rel=0.2)
    assert result["status"] == "pass" and "rounding" in result["note"]


def test_studied_rows_name_their_verdict_and_study():
    """docs/validation.md, "Studies of the rows that differ": each studied row's reason
    starts with its verdict and names the script that shows the sweep."""
    studies = {"lqr-dipole": "study_lqr_dipole", "lqr-fast-rates": "study_lqr_fast_rates",
               "lqr-outage-mean": "study_lqr_outage", "floquet-7.8": "study_floquet",
               "floquet-7.9": "study_floquet", "table6-magnetometer-mean": "study_microsat_noise",
               "microsat-coils-detumble": "study_microsat_coils",
               "microsat-alpha-z": "study_microsat_noise", "lqr-cg-y": "study_lqr_cg_y_ideal",
               "lqr-ideal": "study_lqr_cg_y_ideal"}
    for row_id, script in studies.items():
        reason = _row(row_id).reason
        assert reason.split(" ")[0].rstrip(",:") in ("bounded", "unknown"), (row_id, reason)
        assert f"validation/{script}.py" in reason, row_id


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
    from adcskit.calculators.coil_driver import current_source_response

    _, i = current_source_response(300.0, 5e-3, gbw_hz=2e4, duration_s=0.02)
    assert i[-1, 0] == pytest.approx(0.01, rel=1e-6)
    assert not any(r.id == "coil-driver-settled" for r in ROWS)
