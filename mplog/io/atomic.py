"""Atomic output: every file is written beside its target under a temporary name, then renamed.

A run that fails half way leaves the previous output (or nothing) in place, never half a file. Any
failure to write (no permission, a read-only or virtual file system such as /sys or /proc, a folder
where a file should be, a full disk) becomes one ``OutputError`` naming the target, whichever command
writes. Files get the mode an ordinary ``open`` would give them (0666 less the umask), not the
temporary file's private 0600, so another user (a map_server, a web server) can read them.
"""

from __future__ import annotations

import contextlib
import errno
import functools
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path

from mplog.errors import InputError, OutputError


@functools.cache
def file_mode() -> int:
    """The mode ``open`` gives a new file under this process's umask."""
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


def output_error(target: Path, exc: OSError) -> OutputError:
    """The one-line error for a failed write of ``target``."""
    reason = exc.strerror or str(exc)
    if exc.errno == errno.ENOSPC:
        reason = "no space left on the device"
    elif exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        reason = f"{reason.lower()} (choose a folder you can write to)"
    return OutputError(f"cannot write {target}: {reason}")


def _prepare_folder(folder: Path, target: Path) -> None:
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"cannot write {target}: {folder} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise output_error(target, exc) from None


@contextlib.contextmanager
def atomic_path(target: str | Path) -> Iterator[Path]:
    """A temporary path to write to; renamed onto ``target`` when the block ends without error."""
    target = Path(target)
    if target.is_dir():
        raise OutputError(f"cannot write {target}: it is a folder; name a file")
    _prepare_folder(target.parent, target)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
        os.close(fd)
    except OSError as exc:
        raise output_error(target, exc) from None
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, file_mode())
        os.replace(tmp_path, target)
    except OSError as exc:
        raise output_error(target, exc) from None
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
    _prepare_folder(directory, directory)
    committed = False
    try:
        try:
            stage = Path(tempfile.mkdtemp(prefix=".staging.", dir=directory))
        except OSError as exc:
            raise output_error(directory, exc) from None
        try:
            yield stage
            produced = {p.name for p in stage.iterdir()}
            for name in sorted(produced):
                if (directory / name).is_dir():
                    raise OutputError(f"cannot write {directory / name}: it is a folder; move it away")
            with _signals_held():
                for name in sorted(produced):
                    os.chmod(stage / name, file_mode())
                    os.replace(stage / name, directory / name)
                for name in set(names) - produced:
                    (directory / name).unlink(missing_ok=True)
                committed = True
        except OSError as exc:
            raise output_error(directory, exc) from None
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
