"""The pieces Table I's, the suite's and the hard benchmark's Markdown have in common, written once so the
three reports say them alike. Every piece reads the experiment's document (as its JSON holds it), so a report
renders the same from a fresh run and from its stored folder."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def heading(title: str, doc: Mapping[str, Any], facts: str) -> list[str]:
    """The title and what made the report: the command, the seed, the mplog that ran it, then ``facts``."""
    return [
        f"# {title}",
        "",
        f"Command: `{doc['command']}`  ",
        f"Seed {doc['seed']}, mplog {doc['mplog_version']}, {facts}.",
    ]


def library_time(library: dict[str, Any]) -> str:
    """How much of the wall time went into learning the library (none when it came from the cache)."""
    if library["cached"]:
        return "the library from the cache"
    return f"of which {library['build_seconds']:.0f} s learning the library"


def arm_lines(described: Mapping[str, str]) -> list[str]:
    """Each arm the document ran with what it is (its ``arms``: name -> description)."""
    return [f"`{name}`: {description}" for name, description in described.items()]


def arms_sentence(described: Mapping[str, str]) -> str:
    return "Arms: " + "; ".join(arm_lines(described)) + "."


def outcome_mark(success: bool, reached: bool, touched: str) -> str:
    """A run's outcome in a scenario cell: ok, ``touched`` (ended at the goal but touched an obstacle) or miss."""
    return "ok" if success else f"**{touched}**" if reached else "**miss**"
