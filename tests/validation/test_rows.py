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
