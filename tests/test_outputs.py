"""Every output error is one line and exit code 2, whichever command writes; outputs respect the umask."""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

import pytest

from mplog.errors import OutputError
from mplog.io.atomic import atomic_path, staged_outputs, write_text

UNWRITABLE = "/sys/mplog-test/out.json"
"""sysfs: no one, not even root, may create a file there."""


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> Path:
    from mplog_cli import invoke

    path = tmp_path_factory.mktemp("lib") / "designed.json"
    assert invoke("library", "from-kinematics", "--output", path) == 0
    return path


@pytest.fixture(scope="module")
def extract_folder(tmp_path_factory) -> Path:
    from mplog_cli import invoke

    folder = tmp_path_factory.mktemp("log")
    bag = folder / "log.mcap"
    assert invoke("synth", "--duration", "12", "--azimuth-step", "2", "--seed", "3", "-o", bag) == 0
    assert invoke("extract", bag, "-o", folder / "extract") == 0
    return folder / "extract"


def _one_line_exit_2(mplog, *args: object) -> str:
    code, _, err = mplog(*args)
    assert code == 2, err
    assert err.startswith("mplog: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


@pytest.mark.skipif(not Path("/sys").is_dir(), reason="needs Linux's /sys")
def test_plan_to_sys_proc_or_a_folder(mplog, library, tmp_path):
    base = ["plan", "--library", library, "--world", "lab", "--goal", "1", "0"]
    assert "cannot write /sys/plan.json" in _one_line_exit_2(mplog, *base, "-o", "/sys/plan.json")
    assert "/proc/mplog/plan.json" in _one_line_exit_2(mplog, *base, "-o", "/proc/mplog/plan.json")
    err = _one_line_exit_2(mplog, *base, "-o", tmp_path)
    assert "is a folder; name a file" in err


@pytest.mark.skipif(not Path("/sys").is_dir(), reason="needs Linux's /sys")
def test_every_writing_command_says_it_in_one_line(mplog, library, extract_folder, tmp_path):
    _one_line_exit_2(mplog, "library", "from-kinematics", "-o", UNWRITABLE)
    _one_line_exit_2(mplog, "cluster", extract_folder / "primitives.json", "-o", UNWRITABLE)
    _one_line_exit_2(mplog, "extract", extract_folder.parent / "log.mcap", "-o", "/proc/mplog-extract")
    _one_line_exit_2(mplog, "synth", "--duration", "1", "-o", "/sys/mplog-test/s.mcap")
    _one_line_exit_2(mplog, "report", extract_folder, "-o", "/sys/mplog-report")
    plan = tmp_path / "plan.json"
    assert mplog("plan", "--library", library, "--world", "lab", "--goal", "1", "0", "-o", plan)[0] == 0
    _one_line_exit_2(mplog, "verify", plan, "-o", tmp_path / "run.json", "--mcap", "/sys/mplog-test/run.mcap")
    _one_line_exit_2(mplog, "verify", plan, "-o", UNWRITABLE)


def test_a_file_where_the_folder_should_be(tmp_path):
    blocker = tmp_path / "out"
    blocker.write_text("not a folder")
    with pytest.raises(OutputError, match="is a file, not a folder"):
        write_text(blocker / "x.txt", "hello")
    with pytest.raises(OutputError, match="is a file, not a folder"), staged_outputs(blocker, ["x.txt"]):
        pass
    assert blocker.read_text() == "not a folder"


def test_a_full_disk_is_one_line_and_leaves_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "out.txt"
    target.write_text("old")

    def full(self, *args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self))

    monkeypatch.setattr(Path, "write_text", full)
    with pytest.raises(OutputError, match=f"cannot write {target}: no space left on the device"):
        write_text(target, "new")
    monkeypatch.undo()
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


@pytest.mark.parametrize("umask", [0o022, 0o002, 0o077])
def test_outputs_get_the_mode_the_umask_gives(tmp_path, umask):
    from mplog.io import atomic

    old = os.umask(umask)
    atomic.file_mode.cache_clear()
    try:
        single = write_text(tmp_path / "single.txt", "x")
        with staged_outputs(tmp_path / "set", ["a.txt"]) as stage:
            (stage / "a.txt").write_text("a")
            with atomic_path(stage / "b.txt") as tmp:
                tmp.write_text("b")
    finally:
        os.umask(old)
        atomic.file_mode.cache_clear()
    for path in (single, tmp_path / "set" / "a.txt", tmp_path / "set" / "b.txt"):
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask, path
