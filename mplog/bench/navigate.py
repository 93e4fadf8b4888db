"""``mplog bench navigate``'s workload: adaptive navigation runs timed against the simulated clock.

Each run navigates one goal under one fault set with ground-truth localization and reports its wall time
against the simulated time (the issue's target: at least 10 times faster than real time) and its slowest
and median replanning step (rebuilding the planner when the enabled clusters changed, and the search)
against the duration of one primitive (the target: every replanning step
faster than one primitive).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from mplog.adapt.navigate import NavigatorSettings, run_adaptive
from mplog.primitives.library import Library
from mplog.sim.faults import Faults
from mplog.sim.run_result import NavigationTask, RunResult
from mplog.world import World

NAVIGATE_TARGET_RTF = 10.0
"""Target: navigation with ground-truth localization runs at least 10 times faster than real time."""

FAULT_SETS: dict[str, Faults] = {
    "healthy": Faults(),
    "left capped": Faults(left_speed_cap=5.0),
    "right capped": Faults(right_speed_cap=5.0),
    "both capped": Faults(left_speed_cap=5.0, right_speed_cap=5.0),
}
"""The paper's conditions: healthy, left constrained, right constrained, overload (both sides at 5 rad/s)."""
GOALS: tuple[tuple[float, float], ...] = ((3.0, 2.0), (3.0, -2.0))


@dataclass(frozen=True)
class NavigateTiming:
    condition: str
    goal: tuple[float, float]
    run: RunResult
    wall: float
    """Wall seconds of the whole run (simulation, planning, voting)."""
    primitive_duration: float
    """Seconds of the library's longest primitive."""

    @property
    def real_time_factor(self) -> float:
        return self.run.run_time / self.wall if self.wall > 0 else float("inf")

    @property
    def replan_max(self) -> float:
        return float(self.run.details["adaptation"]["replan_time_max"])

    @property
    def replan_median(self) -> float:
        return float(self.run.details["adaptation"]["replan_time_median"])


def benchmark_navigate(
    library: Library,
    world: World,
    conditions: Sequence[str] = tuple(FAULT_SETS),
    goals: Sequence[tuple[float, float]] = GOALS,
    time_limit: float = 20.0,
    settings: NavigatorSettings | None = None,
    on_run: Callable[[NavigateTiming], None] | None = None,
) -> list[NavigateTiming]:
    """Navigate every goal under every condition, each from a fresh copy of ``library``."""
    timings = []
    duration = max(c.exemplar.duration for c in library)
    for name in conditions:
        for goal in goals:
            fresh = Library.from_dict(library.to_dict())
            task = NavigationTask(world, library.robot, goal=goal, faults=FAULT_SETS[name], time_limit=time_limit)
            start = time.perf_counter()
            run = run_adaptive(task, fresh, settings)
            timing = NavigateTiming(name, goal, run, time.perf_counter() - start, duration)
            timings.append(timing)
            if on_run is not None:
                on_run(timing)
    return timings


def document(timings: Sequence[NavigateTiming]) -> dict[str, Any]:
    """The runs of ``mplog bench navigate --output``: per run what the table prints, then the totals."""
    runs = [
        {
            "condition": t.condition,
            "goal": list(t.goal),
            "success": t.run.success,
            "distance_to_goal": t.run.distance_to_goal,
            "run_time": t.run.run_time,
            "wall": t.wall,
            "replans": t.run.details["adaptation"]["plans"],
            "replan_max": t.replan_max,
            "replan_median": t.replan_median,
        }
        for t in timings
    ]
    sim, wall = sum(t.run.run_time for t in timings), sum(t.wall for t in timings)
    return {
        "runs": runs,
        "simulated": sim,
        "wall": wall,
        "primitive_duration": max(t.primitive_duration for t in timings),
        "slowest_replan": max(t.replan_max for t in timings),
    }


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench navigate``."""
    reached = sum(r["success"] for r in doc["runs"])
    return (
        f"{doc['simulated'] / doc['wall']:.1f}x real time; slowest replanning step "
        f"{doc['slowest_replan'] * 1e3:.0f} ms "
        f"against a {doc['primitive_duration']:g} s primitive; {reached} of {len(doc['runs'])} runs reached the goal"
    )
