"""Fake navigators for the tests of what runs them (experiments, fairness checks, reports): a run is a
straight line from the task's start, as a navigator would report it, built in microseconds."""

from __future__ import annotations

from typing import Any

import numpy as np

from mplog.sim.run_result import NavigationTask, RunResult, WheelSpeeds
from mplog.timeseries import Commands, Trajectory


def straight_run(
    task: NavigationTask,
    *,
    end=None,
    collisions: int = 0,
    localization: str = "ground-truth",
    details: dict[str, Any] | None = None,
) -> RunResult:
    """A straight run from the task's start to ``end`` (default the goal) over 4 s."""
    t = np.linspace(0.0, 4.0, 41)
    sx, sy, syaw = task.start
    ex, ey = end if end is not None else task.goal
    poses = np.column_stack([np.linspace(sx, ex, t.size), np.linspace(sy, ey, t.size), np.full(t.size, syaw)])
    return RunResult(
        planner="fake", world=task.world.name, robot=task.robot.name, start=task.start, goal=task.goal,
        trajectory=Trajectory(t, poses), commands=Commands(t, np.zeros(t.size), np.zeros(t.size)),
        wheels=WheelSpeeds(t, np.zeros((t.size, 4)), np.zeros((t.size, 4))), faults=task.faults, seed=task.seed,
        time_limit=task.time_limit, xy_tolerance=task.xy_tolerance, stop_tolerance=task.stop_tolerance,
        localization=localization, collision_samples=collisions, end_reason="goal reached", details=details or {},
    )  # fmt: skip
