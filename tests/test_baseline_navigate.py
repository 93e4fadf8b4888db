"""Normal navigation end to end in DART: the healthy lab goals, every fault, the run file and log, errors."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from mplog.baseline import run_dwa
from mplog.baseline.calibration import TrackCalibration, builtin_calibration
from mplog.cli import app, main
from mplog.errors import ConfigError, PlanningError
from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.sim.rest import STOP_TIME
from mplog.sim.run_result import NavigationTask, RunResult
from mplog.world import World

JACKAL = Robot.load("jackal")
LAB = World.load("lab")
ENDINGS = (
    "goal reached",
    "time limit",
    "aborted: no valid velocity after recoveries",
    "aborted: no valid plan after recoveries",
)


def _task(goal, time_limit: float = 20.0, **faults) -> NavigationTask:
    return NavigationTask(LAB, JACKAL, goal, faults=Faults(**faults), time_limit=time_limit)


@pytest.mark.parametrize("goal", [(3.0, 2.0), (3.0, -2.0)])
def test_the_healthy_robot_reaches_both_lab_goals(goal):
    truth = run_dwa(_task(goal), localization="ground-truth")
    # Measured: 0.246 m / 5.4 s / 3.48 m to (3, 2), 0.244 m / 5.5 s / 3.49 m to (3, -2).
    assert truth.success and truth.end_reason == "goal reached" and truth.run_time < 8.0
    assert truth.path_length < 1.1 * np.hypot(*goal) and not truth.collided
    odometry = run_dwa(_task(goal))
    # move_base stops as soon as it believes it is within 0.25 m; wheel odometry's centimetre of drift over
    # the run leaves it just outside (measured: 0.253 m from both goals), so it counts as missed.
    assert odometry.end_reason == "goal reached" and odometry.distance_to_goal < 0.27
    assert odometry.localization == "wheel-odometry" and odometry.estimate is not None
    believed = odometry.estimate.poses[-1, :2]
    assert np.hypot(*(believed - goal)) <= 0.25


@pytest.mark.parametrize(
    "faults",
    [
        {"left_speed_cap": 5.0},
        {"right_speed_cap": 5.0},
        {"left_speed_cap": 5.0, "right_speed_cap": 5.0},
        {"wheel_radius_scale_fl": 0.9, "wheel_radius_scale_rl": 0.9},
        {"payload_kg": 10.0},
        {"torque_scale": 0.5},
        {"friction": 0.4},
    ],
)
def test_a_run_under_each_fault_ends_and_writes_a_valid_result(tmp_path, faults):
    task = _task((3.0, -2.0), time_limit=8.0, **faults)
    run = run_dwa(task)
    assert run.end_reason in ENDINGS and run.run_time <= task.time_limit + STOP_TIME + 1e-6
    assert run.planner == "dwa" and run.faults == task.faults
    assert len(run.commands) == run.details["cycles"] + 1 and run.details["plans"]  # and the stop
    again = RunResult.load(run.save(tmp_path / "run.json"))
    for name in ("success", "distance_to_goal", "path_length", "run_time", "end_reason"):
        assert again.summary()[name] == run.summary()[name]
    assert np.array_equal(again.trajectory.poses, run.trajectory.poses) and again.details["outcome"] == run.end_reason


def test_wheel_odometry_is_blind_to_soft_tyres():
    soft = {f"wheel_radius_scale_{w}": 0.9 for w in ("fl", "fr", "rl", "rr")}
    run = run_dwa(_task((3.0, 2.0), time_limit=4.0, **soft))
    believed, real = run.estimate.path_length(), run.path_length
    assert believed / real == pytest.approx(1 / 0.9, rel=0.03)  # the encoders count the nominal radius


def test_runs_are_deterministic_and_write_a_log_extract_can_read(tmp_path):
    task = _task((3.0, 2.0), time_limit=3.0)
    log = tmp_path / "run.mcap"
    first = run_dwa(task, log=log)
    second = run_dwa(task)
    assert np.array_equal(first.trajectory.poses, second.trajectory.poses)
    assert np.array_equal(first.commands.v, second.commands.v)
    from rosbags.highlevel import AnyReader

    with AnyReader([log]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/cmd_vel"] == len(first.commands) == counts["/mplog/localization"] + 1  # and the stop
    assert counts["/mplog/plan"] == len(first.details["plans"]) and counts["/ground_truth"] >= 140


def test_bad_requests_are_one_line_errors(monkeypatch, capsys):
    with pytest.raises(ConfigError, match="baseline localization"):
        run_dwa(_task((3.0, 2.0)), localization="amcl")  # type: ignore[arg-type]
    with pytest.raises(PlanningError, match="goal"):
        run_dwa(_task((4.3, 0.0)))  # inside a box
    monkeypatch.setattr(sys, "argv", ["mplog", "navigate", "--planner", "dwa", "--goal", "4.3", "0"])
    with pytest.raises(SystemExit) as exit_info:
        main()
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and err.count("\n") == 1 and "goal" in err


def test_an_unknown_robot_is_calibrated_on_the_spot(monkeypatch):
    measured = []
    heavier = Robot.from_dict({**JACKAL.to_dict(), "body": {**JACKAL.to_dict()["body"], "mass": 20.0}})
    assert builtin_calibration(heavier) is None

    def fake_calibrate(robot):
        measured.append(robot)
        return TrackCalibration(robot.name, 1.3, 1.3, 0.8)

    monkeypatch.setattr("mplog.baseline.calibration.calibrate_track", fake_calibrate)
    run = run_dwa(NavigationTask(LAB, heavier, (3.0, 2.0), time_limit=0.5))
    assert measured == [heavier] and run.details["calibration"]["source"] == "measured for this run"


def test_navigate_and_calibrate_commands(tmp_path):
    out = tmp_path / "run.json"
    result = CliRunner().invoke(
        app,
        ["navigate", "--planner", "dwa", "--goal", "3", "2", "--time-limit", "2", "--localization",
         "ground-truth", "--output", str(out)],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith("dwa: ") and result.stdout.count("\n") == 1
    assert RunResult.load(out).localization == "ground-truth"
    cal = tmp_path / "cal.json"
    result = CliRunner().invoke(app, ["calibrate", "--output", str(cal)])
    assert result.exit_code == 0, result.output
    assert "track scale 1.451" in result.stdout and TrackCalibration.load(cal).fits(JACKAL)
