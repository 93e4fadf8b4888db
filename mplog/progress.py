"""Progress bars for anything that takes more than a second.

Pipelines call ``task(description, total)`` and advance it; the bars are drawn by rich on stderr,
so stdout stays clean for summaries and machine-readable output. Several tasks may be open at once
(for example a bag read inside an extraction); they share one display.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Iterator

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskProgressColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

_progress: Progress | None = None
_open_tasks = 0


def enabled() -> bool:
    """Bars are drawn on an interactive stderr unless ``MPLOG_NO_PROGRESS`` is set."""
    return sys.stderr.isatty() and not os.environ.get("MPLOG_NO_PROGRESS")


@contextlib.contextmanager
def task(description: str, total: float | None, unit: str = "") -> Iterator[Callable[..., None]]:
    """A progress task; yields ``advance(amount=1, **fields)``. Cheap no-op when bars are off."""
    global _progress, _open_tasks
    if not enabled():
        yield lambda amount=1, **fields: None
        return
    if _progress is None:
        _progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn() if unit == "" else TaskProgressColumn(),
            TextColumn("{task.fields[rate]}"),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
            console=Console(stderr=True),
            transient=True,
        )
        _progress.start()
    task_id = _progress.add_task(description, total=total, rate="")
    _open_tasks += 1
    progress = _progress

    def advance(amount: float = 1, **fields: str) -> None:
        progress.update(task_id, advance=amount, **fields)

    try:
        yield advance
    finally:
        progress.remove_task(task_id)
        _open_tasks -= 1
        if _open_tasks == 0:
            progress.stop()
            _progress = None
