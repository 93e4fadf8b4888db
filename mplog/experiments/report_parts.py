"""The pieces Table I's, the suite's and the hard benchmark's Markdown have in common, written once so the
three reports say them alike."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from mplog import __version__
from mplog.experiments.arms import describe_arms


def heading(title: str, command: str, seed: int, facts: str) -> list[str]:
    """The title and what made the report: the command, the seed, mplog's version, then ``facts``."""
    return [f"# {title}", "", f"Command: `{command}`  ", f"Seed {seed}, mplog {__version__}, {facts}."]


def library_time(library: dict[str, Any]) -> str:
    """How much of the wall time went into learning the library (none when it came from the cache)."""
    if library["cached"]:
        return "the library from the cache"
    return f"of which {library['build_seconds']:.0f} s learning the library"


def arms_sentence(arms: Sequence[str]) -> str:
    return "Arms: " + "; ".join(describe_arms(arms)) + "."


def outcome_mark(success: bool, reached: bool, touched: str) -> str:
    """A run's outcome in a scenario cell: ok, ``touched`` (ended at the goal but touched an obstacle) or miss."""
    return "ok" if success else f"**{touched}**" if reached else "**miss**"
