"""Shared fixtures. Real recordings by others live outside the repo (see ../shared/realdata/SOURCES.md)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

REPO = Path(__file__).resolve().parents[1]


# Hypothesis checks properties, not speed: no per-example deadline, which a loaded machine would miss.
settings.register_profile("mplog", deadline=None)
settings.load_profile("mplog")


def _realdata_dir() -> Path | None:
    candidates = [os.environ.get("MPLOG_REALDATA"), REPO.parent / "shared" / "realdata", "/work/shared/realdata"]
    for c in candidates:
        if c and (Path(c) / "SOURCES.md").is_file():
            return Path(c)
    return None


@pytest.fixture(scope="session")
def realdata() -> Path:
    """The folder of real recordings; tests that need it skip where it is absent."""
    found = _realdata_dir()
    if found is None:
        pytest.skip("real recordings not found (set MPLOG_REALDATA or put them in ../shared/realdata)")
    return found


@pytest.fixture
def mplog(capsys: pytest.CaptureFixture[str]):
    """``mplog(*args) -> (exit code, stdout, stderr)``: the command line, run in-process."""
    from mplog_cli import invoke

    def run(*args: object) -> tuple[int, str, str]:
        code = invoke(*args)
        out, err = capsys.readouterr()
        return code, out, err

    return run


@pytest.fixture(autouse=True)
def _no_progress_bars(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MPLOG_NO_PROGRESS", "1")
