"""``mplog bench dwa`` and ``mplog bench mppi``'s workload: baseline runs timed against the simulated clock.

Each run drives one goal under one fault set and reports its wall time against the simulated time (its
real-time factor) and how long the navigator's control cycles took against the 50 ms control period a
real robot gives them.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from mplog.baseline.calibration import default_calibration
from mplog.baseline.navigator import Localization, run_dwa
from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.sim.run_result import NavigationTask, RunResult
from mplog.world import World


@dataclass(frozen=True)
class BaselineTiming:
    condition: str
    goal: tuple[float, float]
    run: RunResult
    wall: float
    """Wall seconds of the whole run (simulation, planning, control)."""

    @property
    def real_time_factor(self) -> float:
        return self.run.run_time / self.wall if self.wall > 0 else float("inf")

    @property
    def cycle_mean(self) -> float:
        return float(self.run.details["cycle_time"]["mean"])

    @property
    def cycle_max(self) -> float:
        return float(self.run.details["cycle_time"]["max"])


def benchmark_baseline(
    run: Callable[[NavigationTask], RunResult],
    world: World,
    robot: Robot,
    conditions: Mapping[str, Faults],
    goals: Sequence[tuple[float, float]],
    time_limit: float = 20.0,
    on_run: Callable[[BaselineTiming], None] | None = None,
) -> list[BaselineTiming]:
    """``run`` every goal under every condition, each timed on the wall clock."""
    timings = []
    for name, faults in conditions.items():
        for goal in goals:
            task = NavigationTask(world, robot, goal, faults=faults, time_limit=time_limit)
            start = time.perf_counter()
            result = run(task)
            timing = BaselineTiming(name, tuple(goal), result, time.perf_counter() - start)  # type: ignore[arg-type]
            timings.append(timing)
            if on_run is not None:
                on_run(timing)
    return timings


def benchmark_dwa(
    world: World,
    robot: Robot,
    conditions: Mapping[str, Faults],
    goals: Sequence[tuple[float, float]],
    localization: Localization = "wheel-odometry",
    time_limit: float = 20.0,
    on_run: Callable[[BaselineTiming], None] | None = None,
) -> list[BaselineTiming]:
    """The DWA baseline to every goal under every condition; the calibration is loaded (or measured) once,
    outside the timings."""
    calibration = default_calibration(robot)
    return benchmark_baseline(
        lambda task: run_dwa(task, localization=localization, calibration=calibration),
        world,
        robot,
        conditions,
        goals,
        time_limit,
        on_run,
    )
