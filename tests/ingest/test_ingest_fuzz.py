"""A fast seeded subset of ``mplog bench fuzz``: damaged copies of small synthesized bags of every storage
and of the real recordings end in success or one error line, never a traceback, a hang or a changed input;
and an interrupted ``mplog extract`` leaves its output folder exactly as it was."""

from __future__ import annotations

import contextlib
import io
import os
import signal
import subprocess
import sys
import traceback
from pathlib import Path

import numpy as np
import pytest
from bagtools import file_state
from hang import HANG
from mplog_cli import invoke

from mplog.bench.fuzz import MUTATIONS, classify, make_cases, mutate, real_sources, run_case, synthesized_sources


class _Hang(BaseException):
    """Raised by the CPU-time alarm; a BaseException, so no reader's ``except Exception`` can swallow it."""


def _in_process(args: list[str], timeout: float) -> tuple[int | None, str]:
    """The command line run in this process, with a limit on the CPU time it spends (a loop that never ends
    reaches it; the machine's load does not): exit code (None on a hang) and stderr."""
    err = io.StringIO()

    def alarm(*_: object) -> None:
        raise _Hang()

    previous = signal.signal(signal.SIGPROF, alarm)
    signal.setitimer(signal.ITIMER_PROF, timeout)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = invoke(*args)
    except _Hang:
        return None, err.getvalue()
    except Exception:
        return 1, err.getvalue() + traceback.format_exc()
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.signal(signal.SIGPROF, previous)
    return code, err.getvalue()


@pytest.fixture(scope="module")
def sources(tmp_path_factory, request):
    """Small synthesized bags of every storage and variant, and the real recordings where they are."""
    found = synthesized_sources(tmp_path_factory.mktemp("fuzz-sources"), seed=0)
    try:
        return found + real_sources(request.getfixturevalue("realdata"))
    except pytest.skip.Exception:
        return found


def test_every_storage_is_among_the_sources(sources):
    assert {s.storage for s in sources} == {"ros1", "mcap", "sqlite3"}
    assert len(sources) >= 11


def test_damaged_bags_end_in_success_or_one_error_line(sources, tmp_path):
    cases = make_cases(sources, len(MUTATIONS), seed=13, folder=tmp_path)
    outcomes = []
    for i, case in enumerate(cases):
        outcomes.append(run_case(case, "info", 60.0, tmp_path / "out", runner=_in_process))
        if i % 4 == 0:  # extract is slower: every fourth case
            outcomes.append(run_case(case, "extract", 120.0, tmp_path / f"out{i}", runner=_in_process))
    bad = [(o.case.source.name, o.case.mutation, o.case.detail, o.command, o.status, o.message) for o in outcomes]
    bad = [b for b in bad if b[4] not in ("ok", "error")]
    assert not bad, bad
    assert {o.status for o in outcomes} == {"ok", "error"}, "the mutations both spare and break some bags"


def test_mutations_are_seeded_and_each_changes_the_bytes(sources):
    data = sources[0].path.read_bytes()
    for mutation in MUTATIONS:
        a, _ = mutate(data, sources[0].storage, mutation, np.random.default_rng(5))
        b, _ = mutate(data, sources[0].storage, mutation, np.random.default_rng(5))
        assert a == b and a != data, mutation


@pytest.mark.parametrize(
    ("code", "stderr", "status"),
    [
        (0, "note: something\n", "ok"),
        (2, "mplog: error: x.bag: cannot read\n", "error"),
        (2, "mplog: error: a\nmplog: error: b\n", "bad_error"),
        (1, "Traceback (most recent call last):\n  File ...\nAssertionError\n", "traceback"),
        (1, "Aborted!\n", "bad_error"),
    ],
)
def test_outcomes_are_classified(code, stderr, status):
    assert classify(code, stderr)[0] == status


HELD_EXTRACT = """
import signal
import sys
import time

import mplog.extraction as extraction
from mplog.cli import main

where, bag, out = sys.argv[1:]
# Ctrl-C as a terminal delivers it, even where this test runs as a background job (which inherits it ignored).
signal.signal(signal.SIGINT, signal.default_int_handler)


def hold():
    print("held", flush=True)  # the test signals now: the process is where it is told, on any machine
    time.sleep(3600)


if where == "reading":
    register, registered = extraction.LidarOdometry.register, []

    def held_register(self, *args, **kwargs):
        registered.append(1)
        if len(registered) == 10:  # ten scans into the bag
            hold()
        return register(self, *args, **kwargs)

    extraction.LidarOdometry.register = held_register
else:
    write = extraction.write_results_mcap

    def held_write(*args, **kwargs):
        write(*args, **kwargs)  # some outputs staged, others not yet
        hold()

    extraction.write_results_mcap = held_write
sys.argv = ["mplog", "extract", bag, "-o", out, "--threads", "1"]
main()
"""


@pytest.fixture(scope="module")
def short_bag(tmp_path_factory) -> Path:
    """A 3 s log with a coarse lidar: 30 scans, enough to be held ten scans in, and quick to extract whole."""
    bag = tmp_path_factory.mktemp("short") / "short.mcap"
    args = ("--world", "lab", "--seed", "3", "--duration", "3", "--azimuth-step", "6", "--format", "mcap")
    assert invoke("synth", *args, "--output", bag) == 0
    return bag


@pytest.mark.slow
@pytest.mark.parametrize("where", ["reading", "writing"])
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("existed", [True, False])
def test_an_interrupted_extract_leaves_the_output_folder_as_it_was(short_bag, tmp_path, where, signum, existed):
    """The signal comes while ``mplog extract`` reads the bag, or while it writes its outputs (half of them
    staged): held at that point until the test sends it, so no race decides where it lands."""
    out = tmp_path / "out"
    if existed:
        out.mkdir()
        (out / "summary.json").write_text("an earlier run\n")
        (out / "notes.txt").write_text("the user's own file\n")
    before = file_state(out) if existed else None
    env = {**os.environ, "MPLOG_NO_PROGRESS": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-c", HELD_EXTRACT, where, str(short_bag), str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline() == b"held\n", proc.communicate()[1].decode()
        if where == "writing":
            assert list(out.glob(".staging.*/*")), "the outputs are being staged"
        proc.send_signal(signum)
        _, stderr = proc.communicate(timeout=HANG)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode in (130, 143), stderr.decode()  # ended as interrupted, not by finishing or a crash
    assert "Traceback" not in stderr.decode()
    if existed:
        assert file_state(out) == before
    else:
        assert not out.exists()
