"""make_report: report.md (verdict first, numbers, figures), report.json with the same numbers, PNG figures."""

import dataclasses
import json

from report_logs import sim_log

from mplog.report.degradation import DegradationConfig
from mplog.report.pipeline import make_report
from mplog.robot import Robot

ROBOT = Robot.load()
QUICK = DegradationConfig(bootstrap=20)


def test_a_report_with_a_reference_says_the_fault_first_and_shows_the_truth_apart(tmp_path):
    result = make_report(sim_log("left_cap5"), tmp_path, ROBOT, reference=sim_log("healthy"), config=QUICK)
    md = result.markdown.read_text()
    lines = md.splitlines()
    assert lines[0] == "# Degradation report: left_cap5 (seed 0)"
    assert lines[2].startswith("**Verdict.** Degraded (against the healthy reference): left side limited to about 5.")
    assert md.index("## Estimates") < md.index("## What the wheel encoders say") < md.index("## Simulator truth")
    assert md.index("## Simulator truth") < md.index("## Figures")
    for name in ("twist.png", "wheels.png", "trajectory.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"]({name})" in md
    doc = json.loads(result.json.read_text())
    assert doc["format"] == "mplog.report" and doc["version"] == 1
    assert doc["verdict"]["degraded"] is True
    assert doc["verdict"]["findings"][0]["kind"] == "speed_cap"
    assert doc["estimates"]["left"]["cap"]["value"] == result.estimates.left.cap.value
    assert doc["estimates"]["right"]["cap"] is None
    assert doc["reference_estimates"]["left"]["saturated"] is False
    assert doc["truth"]["left_cap"] == 5.0
    assert doc["encoders"]["max_speed"][0] < 5.2


def test_without_reference_truth_or_encoders_those_sections_are_absent(tmp_path):
    log = dataclasses.replace(sim_log("healthy"), joint_states=None, truth=None)
    result = make_report(log, tmp_path, ROBOT, config=QUICK)
    md = result.markdown.read_text()
    # 60 s of teleop may not drive a side fast enough to rule out a cap: no fault, found or invented.
    assert not result.verdict.degraded and "(against the nominal robot description)" in md.split("\n")[2]
    assert "No healthy reference: the baseline is the nominal `jackal` description" in md
    assert "encoders" not in md and "Simulator truth" not in md
    doc = json.loads(result.json.read_text())
    assert doc["reference"] is None and doc["truth"] is None and doc["encoders"] is None
    assert doc["verdict"]["degraded"] is False


def test_truth_can_be_left_out(tmp_path):
    result = make_report(sim_log("healthy"), tmp_path, ROBOT, show_truth=False, config=QUICK)
    assert "Simulator truth" not in result.markdown.read_text()
