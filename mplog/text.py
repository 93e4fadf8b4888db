"""Small helpers for the sentences and tables mplog prints."""

from __future__ import annotations

from collections.abc import Iterable, Sequence


def counted(n: int, noun: str, plural: str | None = None) -> str:
    """'1 cluster', '2 clusters', '0 clusters' (``plural`` for nouns that do not just take an s)."""
    return f"{n} {noun if n == 1 else plural or noun + 's'}"


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    """A Markdown table's lines (header, rule, one line per row), cells as given: the reports print them alike."""
    lines = [_table_line(header), _table_line(["---"] * len(header))]
    for row in rows:
        if len(row) != len(header):
            raise ValueError(f"a table row has {len(row)} cells for {len(header)} columns: {list(row)}")
        lines.append(_table_line(row))
    return lines


def _table_line(cells: Sequence[str]) -> str:
    return "| " + " | ".join(cells) + " |"
