"""Atomic output: every file is written beside its target under a temporary name, then renamed.

A run that fails half way leaves the previous output (or nothing) in place, never half a file.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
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
    never mixes two runs; on error the folder is left as it was.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".staging.", dir=directory))
    try:
        yield stage
        produced = {p.name for p in stage.iterdir()}
        for name in sorted(produced):
            os.replace(stage / name, directory / name)
        for name in set(names) - produced:
            (directory / name).unlink(missing_ok=True)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def refuse_overwriting_inputs(inputs: Iterable[str | Path | None], outputs: Iterable[str | Path | None]) -> None:
    """An InputError if an output names the same file as an input: mplog never writes over its inputs."""
    given = {Path(p).resolve(): Path(p) for p in inputs if p is not None}
    for out in outputs:
        if out is not None and Path(out).resolve() in given:
            raise InputError(f"output {out} is one of the inputs; mplog never overwrites its inputs, name another file")
