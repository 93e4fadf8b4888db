"""Progress off a terminal: plain periodic lines on stderr (a heartbeat under nohup or CI), silenced by
MPLOG_NO_PROGRESS."""

from __future__ import annotations

from mplog import progress


class _Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def test_plain_lines_every_heartbeat_when_not_a_terminal(monkeypatch, capsys):
    monkeypatch.delenv("MPLOG_NO_PROGRESS", raising=False)
    clock = _Clock()
    monkeypatch.setattr(progress.time, "monotonic", clock)
    with progress.task("extract (scans)", total=100) as advance:
        for _ in range(100):
            clock.now += 0.5
            advance(1)
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert out == ""
    assert len(lines) == 5 + 1, lines  # 50 s of work: a line every 10 s, and the end
    assert lines[0] == "extract (scans): 20/100 (20%), 10 s elapsed"
    assert lines[-1] == "extract (scans): 100/100 (100%), 50 s elapsed: done"


def test_a_quick_task_says_nothing_and_the_switch_silences_a_slow_one(monkeypatch, capsys):
    monkeypatch.delenv("MPLOG_NO_PROGRESS", raising=False)
    clock = _Clock()
    monkeypatch.setattr(progress.time, "monotonic", clock)
    with progress.task("quick", total=None, unit=" s") as advance:
        advance(3)
    assert capsys.readouterr().err == ""
    monkeypatch.setenv("MPLOG_NO_PROGRESS", "1")
    with progress.task("slow", total=10) as advance:
        for _ in range(10):
            clock.now += 60
            advance(1)
    assert capsys.readouterr().err == ""


def test_an_unknown_total_counts_up(monkeypatch, capsys):
    monkeypatch.delenv("MPLOG_NO_PROGRESS", raising=False)
    clock = _Clock()
    monkeypatch.setattr(progress.time, "monotonic", clock)
    with progress.task("planning (expansions)", total=None) as advance:
        clock.now += 11
        advance(500)
    assert capsys.readouterr().err.splitlines()[0] == "planning (expansions): 500, 11 s elapsed"
