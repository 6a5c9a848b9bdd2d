"""The breakdown table of a received folder: a number field holding anything else (a string, a
bool, NaN) is left out of the page, never an exception that stops the report."""

import pytest

from moo.report.breakdown import breakdown_html


@pytest.mark.parametrize("field, reached", [("clearance_m", True), ("start_moved_deg", True),
                                            ("reach_margin", False), ("short_m", False)])
@pytest.mark.parametrize("value", ["<b>x</b>", True, float("nan"), [1.0]])
def test_a_number_field_holding_anything_else_is_left_out(field, reached, value):
    html = breakdown_html([{"label": "F5", "task": "type", "status": "reached" if reached else "no_path",
                            "reached": reached, field: value}])
    assert "<b>x</b>" not in html
    assert not any(words in html for words in ("clearance", "start moved", "reach envelope", "m short"))
    # a finite number is shown
    shown = breakdown_html([{"label": "F5", "task": "type", "status": "reached" if reached else "no_path",
                             "reached": reached, field: 0.25}])
    assert any(words in shown for words in ("clearance 0.250", "start moved 0", "envelope (margin 0.250",
                                            "0.250 m short"))
