"""The issue's wrong verdicts, on simulated logs: a cap is not read as a soft tyre, a short log is not called
healthy or faulty when it cannot tell."""

from __future__ import annotations

from report_logs import sim_log

from mplog.report.degradation import DegradationConfig, estimate_degradation
from mplog.report.verdict import judge
from mplog.robot import Robot

ROBOT = Robot.load()
QUICK = DegradationConfig(bootstrap=40)


def _estimates(name: str, seed: int = 0, duration: float = 60.0):
    log = sim_log(name, seed, duration)
    return estimate_degradation(log.trajectory, log.commands, ROBOT, QUICK, seed, log.smoothing)[0]


def test_a_right_cap_of_3_5_is_named_alone_not_also_as_a_soft_left_tyre():
    v = judge(_estimates("right_cap3.5", seed=1), ROBOT, _estimates("healthy"))
    assert [(f.kind, f.side) for f in v.findings] == [("speed_cap", "right")], v.sentence
    assert "tyre" not in v.sentence


def test_a_short_healthy_log_is_not_called_degraded():
    v = judge(_estimates("healthy", seed=2, duration=20.0), ROBOT)
    assert not v.degraded, v.sentence
    assert v.status in ("inconclusive", "healthy")


def test_a_short_log_under_a_left_cap_is_never_called_nominal_on_that_side():
    v = judge(_estimates("left_cap5", seed=3, duration=20.0), ROBOT, _estimates("healthy", duration=20.0))
    assert "left side nominal" not in v.sentence, v.sentence
    assert any(f.kind == "speed_cap" and f.side == "left" for f in v.findings) or any(
        u.kind == "speed_cap" and u.side == "left" for u in v.unknowns
    )
