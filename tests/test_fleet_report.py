"""mplog fleet report on a tiny simulated fleet: the degrading robots found, the healthy one healthy,
each onset within two days of the truth. The logs are localized by their ground-truth pose topic so the
test stays short (KISS-ICP inside a task is exercised by tests/test_fleet_extract.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from mplog.fleet.extract import fleet_extract
from mplog.fleet.inputs import collect_logs
from mplog.fleet.report import make_fleet_report
from mplog.fleet.store import FleetSettings
from mplog.io.jsonfile import read_document


@pytest.mark.slow
def test_fleet_report_finds_who_degrades_and_since_when(tmp_path: Path, mplog) -> None:
    code, out, _ = mplog("synth", "fleet", "--robots", "3", "--days", "7", "--duration", "15", "-o", tmp_path / "fleet")
    assert code == 0 and "robot02 tyre from day 2" in out and "robot03 motor from day 3" in out
    truth = read_document(tmp_path / "fleet" / "fleet_truth.json", "fleet_truth", 1)
    assert [r["history"] for r in truth["robots"]] == ["healthy", "tyre", "motor"]
    settings = FleetSettings(pose_topic="/ground_truth", bootstrap=30)
    run = fleet_extract(collect_logs([tmp_path / "fleet" / "manifest.csv"]), tmp_path / "out", settings, workers=2)
    assert len(run.done) == 21 and not run.failed
    histories = {h.robot: h for h in make_fleet_report(tmp_path / "out", tmp_path / "report")}
    assert not histories["robot01"].alerts, [(s.quantity, s.change.tolist()) for s in histories["robot01"].series]
    tyre = {s.quantity: s for s in histories["robot02"].alerts}
    assert "radius_ratio" in tyre and abs(tyre["radius_ratio"].onset.day - 2) <= 2
    assert tyre["radius_ratio"].change[-1] < -0.03
    motor = {s.quantity: s for s in histories["robot03"].alerts}
    assert "left_top_speed" in motor and abs(motor["left_top_speed"].onset.day - 3) <= 2
    assert "right_top_speed" not in motor
    doc = read_document(tmp_path / "report" / "fleet.json", "fleet", 1)
    assert [r["status"] for r in doc["robots"]][:1] == ["healthy"]
    for name in ("fleet.md", "overview.png", "timeline_robot02.png"):
        assert (tmp_path / "report" / name).is_file()
    assert "robot03" in (tmp_path / "report" / "fleet.md").read_text()
    code, out, _ = mplog("fleet", "library", tmp_path / "out", "--shared", "-o", tmp_path / "libs")
    assert code == 0 and out.count("\n") == 4
    from mplog.primitives.library import Library

    robot02 = Library.load(tmp_path / "libs" / "robot02.json")
    assert len(robot02.provenance["sources"]) == 7 and {s["robot"] for s in robot02.provenance["sources"]} == {
        "robot02"
    }
    shared = Library.load(tmp_path / "libs" / "fleet.json")
    assert len(shared.provenance["sources"]) == 21 and shared.member_count == sum(
        Library.load(tmp_path / "libs" / f"robot0{i}.json").member_count for i in (1, 2, 3)
    )
