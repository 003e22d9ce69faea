"""The rows of ``adcskit validate``: every published result of the two documents against the
run of its preset. A row that reaches the published value passes; one that does not is
``differs`` with its reason (docs/validation.md) and must stay inside the range adcskit
measures today; ``fail`` is a regression."""

import pytest

from adcskit.validation import ROWS


@pytest.mark.parametrize("row", ROWS, ids=[r.id for r in ROWS])
def test_row(row):
    result = row.evaluate()
    assert result["status"] != "fail", result
    if result["status"] == "differs":
        assert row.reason, "a row that differs names its reason"


def test_every_row_names_a_published_value_and_a_tolerance():
    assert len({r.id for r in ROWS}) == len(ROWS)
    for r in ROWS:
        assert r.published and r.tolerance and r.source
