"""``mplog bench dwa``, ``mppi`` and ``navigate`` time every navigator over the same conditions, goals and
time limit (each given STOP_TIME to come to rest after it), and write what they print (runs of one second
keep the test short)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mplog.sim.rest import STOP_TIME


@pytest.mark.parametrize(
    ("command", "summary"),
    [("dwa", "dwa: 12.0 s simulated"), ("mppi", "mppi: 160 control cycles"), ("navigate", "navigate: ")],
)
def test_each_navigator_is_timed_over_the_same_runs(tmp_path: Path, mplog, command: str, summary: str) -> None:
    code, out, err = mplog("bench", command, "--time-limit", "1", "--output", tmp_path / "bench.json")
    assert code == 0, err
    assert out.splitlines()[-1].startswith(summary)
    doc = json.loads((tmp_path / "bench.json").read_text())
    runs = [(r["condition"], tuple(r["goal"])) for r in doc["runs"]]
    conditions = ("healthy", "left capped", "right capped", "both capped")
    assert runs == [(c, g) for c in conditions for g in ((3.0, 2.0), (3.0, -2.0))]
    assert all(r["run_time"] == pytest.approx(1.0 + STOP_TIME, abs=0.011) and r["wall"] > 0 for r in doc["runs"])
    assert doc["simulated"] == pytest.approx(sum(r["run_time"] for r in doc["runs"]))
    if command == "navigate":
        assert doc["primitive_duration"] > 0
        assert doc["slowest_replan"] == max(r["replan_max"] for r in doc["runs"]) > 0
    else:
        assert doc["slowest_cycle"] == max(r["cycle_time"]["max"] for r in doc["runs"]) > 0
