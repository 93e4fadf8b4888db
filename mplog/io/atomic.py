"""Atomic output: every file is written beside its target under a temporary name, then renamed.

A run that fails half way leaves the previous output (or nothing) in place, never half a file.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path

from mplog.errors import InputError


@contextlib.contextmanager
def atomic_path(target: str | Path) -> Iterator[Path]:
    """A temporary path to write to; renamed onto ``target`` when the block ends without error."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, target)
    finally:
        tmp_path.unlink(missing_ok=True)


def write_text(target: str | Path, text: str) -> Path:
    """Write ``text`` to ``target`` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_text(text)
    return Path(target)


def write_bytes(target: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``target`` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_bytes(data)
    return Path(target)


@contextlib.contextmanager
def staged_outputs(directory: str | Path, names: Iterable[str]) -> Iterator[Path]:
    """A staging folder for a set of outputs that replace the files ``names`` in ``directory`` together.

    Write the outputs into the yielded folder. When the block ends without error each staged file is
    renamed into ``directory`` and any of ``names`` the run did not produce is removed, so the folder
    never mixes two runs; on error or interruption (Ctrl-C, SIGTERM: ``interrupts_as_exceptions``) the
    folder is left exactly as it was, and a folder the run created is removed again. The renames run with
    SIGINT and SIGTERM held back, so an interruption cannot fall between two of them.
    """
    directory = Path(directory)
    created = not directory.exists()
    directory.mkdir(parents=True, exist_ok=True)
    committed = False
    try:
        stage = Path(tempfile.mkdtemp(prefix=".staging.", dir=directory))
        try:
            yield stage
            with _signals_held():
                produced = {p.name for p in stage.iterdir()}
                for name in sorted(produced):
                    os.replace(stage / name, directory / name)
                for name in set(names) - produced:
                    (directory / name).unlink(missing_ok=True)
                committed = True
        finally:
            shutil.rmtree(stage, ignore_errors=True)
    finally:
        if created and not committed:
            shutil.rmtree(directory, ignore_errors=True)


_HELD = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM are delivered after the block, not inside it (main thread, POSIX only)."""
    can_hold = hasattr(signal, "pthread_sigmask") and threading.current_thread() is threading.main_thread()
    if can_hold:
        signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    try:
        yield
    finally:
        if can_hold:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, _HELD)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so every cleanup runs."""


def interrupts_as_exceptions() -> None:
    """Make SIGTERM raise ``Terminated`` (as SIGINT raises KeyboardInterrupt), so outputs are cleaned up."""

    def _raise(signum: int, frame: object) -> None:
        raise Terminated()

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _raise)


def refuse_overwriting_inputs(inputs: Iterable[str | Path | None], outputs: Iterable[str | Path | None]) -> None:
    """An InputError if an output names the same file as an input: mplog never writes over its inputs."""
    given = {Path(p).resolve(): Path(p) for p in inputs if p is not None}
    for out in outputs:
        if out is not None and Path(out).resolve() in given:
            raise InputError(f"output {out} is one of the inputs; mplog never overwrites its inputs, name another file")
