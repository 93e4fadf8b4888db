"""What a benchmark gives back (``Measured``: the lines it prints and the document it writes), and what a reader of
its figures needs besides the figures: the machine, its load when the benchmark started and ended (the machine may
be shared, and wall times depend on it), when, which mplog and the exact command line. ``mplog bench`` marks the
start before any benchmark runs; every ``--output`` goes through ``write_bench``, which adds these under
``recorded``.
"""

from __future__ import annotations

import os
import platform
import shlex
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from mplog import __version__


@dataclass(frozen=True)
class Start:
    utc: str
    load: tuple[float, float, float]
    command: str


@dataclass(frozen=True)
class Measured:
    """What one ``mplog bench`` command prints and, given ``--output``, writes."""

    name: str
    """The command after ``mplog bench``; its document's kind is ``mplog.bench_<name>``."""
    version: int
    lines: Sequence[object]
    """Lines of text, or rich renderables (a table), in the order they are printed."""
    body: dict[str, Any] | None
    """The ``--output`` document's body (``write_bench`` adds the conditions); None where the bench wrote it as it
    ran."""


_started: Start | None = None


def _utc_now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def begin(argv: list[str] | None = None) -> Start:
    """Mark the start of a benchmark: the time, the load average and the command line that runs it."""
    global _started
    args = sys.argv[1:] if argv is None else argv
    _started = Start(_utc_now(), os.getloadavg(), shlex.join(["mplog", *args]))
    return _started


def conditions() -> dict[str, Any]:
    """The machine, the load at the start and now, the dates, mplog's version and commit, and the command.

    Called without ``begin`` (a benchmark run from Python), the start is now."""
    from mplog.provenance import git_commit  # here: ``begin`` runs before every bench command, even its --help

    start = _started or begin()
    return {
        "command": start.command,
        "started_utc": start.utc,
        "ended_utc": _utc_now(),
        "load_start": list(start.load),
        "load_end": list(os.getloadavg()),
        "cpus": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "mplog_version": __version__,
        "git_commit": git_commit(),
    }


def write_bench(path: str | Path, name: str, version: int, body: dict[str, Any]) -> Path:
    """Write a benchmark's figures as a versioned ``mplog.bench_<name>`` document with its ``recorded`` conditions."""
    from mplog.io.jsonfile import write_document

    return write_document(path, f"bench_{name}", version, {**body, "recorded": conditions()})
