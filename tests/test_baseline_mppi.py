"""The Nav2 MPPI baseline end to end in DART: the healthy lab goals, repeatability, the log, and bad requests."""

from __future__ import annotations

import sys
from dataclasses import replace

import numpy as np
import pytest

from mplog.baseline.mppi import run_mppi
from mplog.baseline.mppi.settings import MppiSettings
from mplog.cli import main
from mplog.errors import ConfigError, PlanningError
from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.sim.run_result import NavigationTask, RunResult
from mplog.world import World

JACKAL = Robot.load("jackal")
LAB = World.load("lab")
SMALL = MppiSettings.for_robot(JACKAL, 1.5, batch_size=500)


def _task(goal, time_limit: float = 20.0, seed: int = 0, **faults) -> NavigationTask:
    return NavigationTask(LAB, JACKAL, goal, faults=Faults(**faults), time_limit=time_limit, seed=seed)


@pytest.mark.parametrize("goal", [(3.0, 2.0), (3.0, -2.0)])
def test_the_healthy_robot_reaches_both_lab_goals(goal):
    run = run_mppi(_task(goal), localization="ground-truth", settings=SMALL)
    # Measured at batch 500: 0.25 m / 8.0 s / 3.46 m to (3, 2), 0.24 m / 8.2 s / 3.49 m to (3, -2).
    assert run.success and run.end_reason == "goal reached" and not run.collided
    assert run.run_time < 12.0 and run.path_length < 1.1 * np.hypot(*goal)
    assert run.planner == "mppi" and run.details["recoveries"] == [] and run.estimate is None
    cycles = run.details["cycle_time"]
    assert cycles["batch_size"] == 500 and cycles["cycles"] == len(run.commands) - 1  # and the stop


def test_the_goal_checker_stops_at_the_tasks_stop_tolerance(tmp_path):
    task = replace(_task((3.0, 2.0)), stop_tolerance=0.1)  # the stop rule every navigator gets, not xy_tolerance
    run = run_mppi(task, localization="wheel-odometry", settings=SMALL)
    believed = run.estimate.poses[-1, :2]
    assert run.end_reason == "goal reached" and np.hypot(*(believed - (3.0, 2.0))) <= 0.1
    assert run.localization == "wheel-odometry" and run.details["settings"]["nav2"]["xy_goal_tolerance"] == 0.1
    again = RunResult.load(run.save(tmp_path / "run.json"))
    assert again.end_reason == run.end_reason and again.distance_to_goal == run.distance_to_goal
    assert again.details["cycle_time"]["median"] == run.details["cycle_time"]["median"]


def test_the_same_seed_gives_the_same_run_and_a_log_extract_can_read(tmp_path):
    settings = replace(SMALL, batch_size=200)
    log = tmp_path / "run.mcap"
    first = run_mppi(_task((3.0, 2.0), time_limit=2.0), settings=settings, log=log)
    second = run_mppi(_task((3.0, 2.0), time_limit=2.0), settings=settings)
    other = run_mppi(_task((3.0, 2.0), time_limit=2.0, seed=1), settings=settings)
    assert np.array_equal(first.commands.v, second.commands.v) and np.array_equal(first.commands.w, second.commands.w)
    assert np.array_equal(first.trajectory.poses, second.trajectory.poses)
    assert not np.array_equal(first.commands.w, other.commands.w)
    from rosbags.highlevel import AnyReader

    with AnyReader([log]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/cmd_vel"] == len(first.commands) == counts["/mplog/localization"] + 1  # and the stop
    assert counts["/mplog/plan"] == len(first.details["plans"]) and counts["/ground_truth"] >= 90


def test_bad_requests_are_one_line_errors(monkeypatch, capsys):
    with pytest.raises(ConfigError, match="localization 'amcl': use one of"):
        run_mppi(_task((3.0, 2.0)), localization="amcl")
    with pytest.raises(PlanningError, match="inside an obstacle"):
        run_mppi(_task((4.3, 0.0)))
    for goal, message in ((("4.3", "0"), "inside an obstacle"), (("30", "0"), "off the map")):
        monkeypatch.setattr(sys, "argv", ["mplog", "navigate", "--planner", "mppi", "--goal", *goal])
        with pytest.raises(SystemExit) as exit_info:
            main()
        err = capsys.readouterr().err
        assert exit_info.value.code == 2 and err.count("\n") == 1 and message in err
