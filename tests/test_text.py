"""The Markdown table helper the reports share."""

from __future__ import annotations

import pytest

from mplog.text import markdown_table


def test_a_table_is_its_header_a_rule_and_one_line_per_row() -> None:
    assert markdown_table(("arm", "success"), [["`ours`", "3/4"], ["`dwa`", "-"]]) == [
        "| arm | success |",
        "| --- | --- |",
        "| `ours` | 3/4 |",
        "| `dwa` | - |",
    ]
    assert markdown_table(["only"], []) == ["| only |", "| --- |"]


def test_a_row_of_the_wrong_width_is_refused() -> None:
    with pytest.raises(ValueError, match="2 cells for 3 columns"):
        markdown_table(("a", "b", "c"), [["1", "2"]])
