"""Navigation runs timed on the wall clock against the simulated one: the loop of ``mplog bench navigate``,
``dwa`` and ``mppi``, so every navigator is timed over the same conditions, goals and time limit."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.sim.run_result import NavigationTask, RunResult
from mplog.world import World


@dataclass(frozen=True)
class TimedRun:
    condition: str
    goal: tuple[float, float]
    run: RunResult
    wall: float
    """Wall seconds of the whole run (simulation, planning, control)."""

    @property
    def real_time_factor(self) -> float:
        return self.run.run_time / self.wall if self.wall > 0 else float("inf")

    def record(self) -> dict[str, Any]:
        """What every bench's JSON gives of a run, before its navigator's own timings."""
        return {
            "condition": self.condition,
            "goal": list(self.goal),
            "success": self.run.success,
            "distance_to_goal": self.run.distance_to_goal,
            "run_time": self.run.run_time,
            "wall": self.wall,
        }


def totals(timings: Sequence[TimedRun]) -> dict[str, float]:
    """Simulated and wall seconds of all the runs."""
    return {"simulated": sum(t.run.run_time for t in timings), "wall": sum(t.wall for t in timings)}


def time_runs(
    drive: Callable[[NavigationTask], RunResult],
    world: World,
    robot: Robot,
    conditions: Mapping[str, Faults],
    goals: Sequence[tuple[float, float]],
    time_limit: float = 20.0,
    on_run: Callable[[TimedRun], None] | None = None,
) -> list[TimedRun]:
    """``drive`` to every goal under every condition, each run timed on the wall clock."""
    timings = []
    for name, faults in conditions.items():
        for goal in goals:
            task = NavigationTask(world, robot, goal, faults=faults, time_limit=time_limit)
            start = time.perf_counter()
            result = drive(task)
            timing = TimedRun(name, (goal[0], goal[1]), result, time.perf_counter() - start)
            timings.append(timing)
            if on_run is not None:
                on_run(timing)
    return timings
