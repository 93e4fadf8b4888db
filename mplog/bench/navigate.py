"""``mplog bench navigate``'s workload: adaptive navigation runs timed against the simulated clock.

Each run navigates one goal under one fault set with ground-truth localization and reports its wall time
against the simulated time (the issue's target: at least 10 times faster than real time) and its slowest
and median replanning step (rebuilding the planner when the enabled clusters changed, and the search)
against the duration of one primitive (the target: every replanning step
faster than one primitive).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from mplog.adapt.navigate import NavigatorSettings, run_adaptive
from mplog.bench.timed_runs import TimedRun, time_runs, totals
from mplog.primitives.library import Library
from mplog.sim.faults import Faults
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


def benchmark_navigate(
    library: Library,
    world: World,
    conditions: Sequence[str] = tuple(FAULT_SETS),
    goals: Sequence[tuple[float, float]] = GOALS,
    time_limit: float = 20.0,
    settings: NavigatorSettings | None = None,
    on_run: Callable[[TimedRun], None] | None = None,
) -> list[TimedRun]:
    """Navigate every goal under every condition, each from a fresh copy of ``library`` (copied inside the
    timing: about 2 ms for the designed library, against tenths of a second of wall time a run)."""
    return time_runs(
        lambda task: run_adaptive(task, Library.from_dict(library.to_dict()), settings),
        world,
        library.robot,
        {name: FAULT_SETS[name] for name in conditions},
        goals,
        time_limit,
        on_run,
    )


def primitive_duration(library: Library) -> float:
    """Seconds of the library's longest primitive: what one replanning step must beat."""
    return max(c.exemplar.duration for c in library)


def replan_times(timing: TimedRun) -> tuple[float, float]:
    """The slowest and the median replanning step of a run, in seconds."""
    adaptation = timing.run.details["adaptation"]
    return float(adaptation["replan_time_max"]), float(adaptation["replan_time_median"])


def document(timings: Sequence[TimedRun], duration: float) -> dict[str, Any]:
    """The runs of ``mplog bench navigate --output``: per run what the table prints, then the totals."""
    runs = []
    for t in timings:
        replan_max, replan_median = replan_times(t)
        runs.append(
            {
                **t.record(),
                "replans": t.run.details["adaptation"]["plans"],
                "replan_max": replan_max,
                "replan_median": replan_median,
            }
        )
    return {
        "runs": runs,
        **totals(timings),
        "primitive_duration": duration,
        "slowest_replan": max(r["replan_max"] for r in runs),
    }


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench navigate``."""
    reached = sum(r["success"] for r in doc["runs"])
    return (
        f"{doc['simulated'] / doc['wall']:.1f}x real time; slowest replanning step "
        f"{doc['slowest_replan'] * 1e3:.0f} ms "
        f"against a {doc['primitive_duration']:g} s primitive; {reached} of {len(doc['runs'])} runs reached the goal"
    )
