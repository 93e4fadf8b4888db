"""Progress for anything that takes more than a second.

Pipelines call ``task(description, total)`` and advance it; progress goes to stderr, so stdout stays
clean for summaries and machine-readable output. On a terminal, rich draws bars (several tasks open at
once, for example a bag read inside an extraction, share one display). Elsewhere (a pipe, a file,
``nohup``, CI) a plain line every ``HEARTBEAT_SECONDS`` says how far each running task has come, so a
long run shows it is alive. ``MPLOG_NO_PROGRESS=1`` silences both.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any

HEARTBEAT_SECONDS = 10.0
"""Seconds between the plain progress lines written when stderr is not a terminal."""

_progress: Any = None
_open_tasks = 0


def enabled() -> bool:
    """Progress is shown unless ``MPLOG_NO_PROGRESS`` is set."""
    return not os.environ.get("MPLOG_NO_PROGRESS")


@contextlib.contextmanager
def task(description: str, total: float | None, unit: str = "") -> Iterator[Callable[..., None]]:
    """A progress task; yields ``advance(amount=1, **fields)``. Cheap no-op when progress is off."""
    if not enabled():
        yield lambda amount=1, **fields: None
    elif sys.stderr.isatty():
        with _bar(description, total, unit) as advance:
            yield advance
    else:
        with _heartbeat(description, total, unit) as advance:
            yield advance


@contextlib.contextmanager
def _heartbeat(description: str, total: float | None, unit: str) -> Iterator[Callable[..., None]]:
    """Plain lines on stderr: where the task is, at most every ``HEARTBEAT_SECONDS``, and when it ends."""
    start = time.monotonic()
    state = {"done": 0.0, "last": start, "said": False}

    def line(now: float) -> str:
        done = state["done"]
        where = (
            f"{done:g}{unit}" if total is None else f"{done:g}/{total:g}{unit} ({100 * done / max(total, 1e-12):.0f}%)"
        )
        return f"{description}: {where}, {now - start:.0f} s elapsed"

    def advance(amount: float = 1, **fields: str) -> None:
        state["done"] += amount
        now = time.monotonic()
        if now - state["last"] >= HEARTBEAT_SECONDS:
            extra = "".join(f", {v}" for v in fields.values() if v)
            print(line(now) + extra, file=sys.stderr, flush=True)
            state["last"], state["said"] = now, True

    yield advance
    if state["said"]:
        print(f"{line(time.monotonic())}: done", file=sys.stderr, flush=True)


@contextlib.contextmanager
def _bar(description: str, total: float | None, unit: str) -> Iterator[Callable[..., None]]:
    global _progress, _open_tasks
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
