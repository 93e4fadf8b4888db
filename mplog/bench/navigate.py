"""``mplog bench navigate`` (``navigate_bench``): adaptive navigation runs timed against the simulated clock.

Each run navigates one goal under one fault set with ground-truth localization and reports its wall time
against the simulated time (the target: at least 10 times faster than real time) and its slowest
and median replanning step (rebuilding the planner when the enabled clusters changed, and the search)
against the duration of one primitive (the target: every replanning step
faster than one primitive).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from mplog.adapt.navigate import NavigatorSettings, run_adaptive
from mplog.bench.record import Measured
from mplog.bench.timed_runs import TimedRun, time_runs, totals
from mplog.primitives.library import Library
from mplog.robot import Robot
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
    """Navigate every goal under every condition, each from a fresh copy of ``library`` (the copy is inside the
    timing, as in a run of ``mplog navigate``)."""
    return time_runs(
        lambda task: run_adaptive(task, Library.from_dict(library.to_dict()), settings),
        world,
        library.robot,
        {name: FAULT_SETS[name] for name in conditions},
        goals,
        time_limit,
        on_run,
    )


def library_or_designed(path: Path | None, robot: Robot) -> Library:
    """The library file at ``path``, or the robot's designed library (``mplog library from-kinematics``)."""
    from mplog.primitives.kinematic import designed_library

    return Library.load(path) if path is not None else designed_library(robot)


def navigate_bench(
    library: Library, library_name: str, world: World, time_limit: float = 20.0, adapt: bool = True
) -> Measured:
    """``mplog bench navigate``: ``benchmark_navigate``, a line per run, and the real-time factor and slowest
    replanning step against their targets."""
    from mplog.progress import task

    with task("bench navigate (runs)", total=len(FAULT_SETS) * len(GOALS)) as advance:
        timings = benchmark_navigate(
            library,
            world,
            time_limit=time_limit,
            settings=NavigatorSettings(adapt=adapt),
            on_run=lambda _: advance(1),
        )
    lines = [
        f"library: {library_name} ({len(library.enabled_exemplars())} enabled clusters); ground truth; "
        f"{'adapting' if adapt else 'no adaptation (replanning only)'}",
        "condition     goal      result   dist m  sim s  wall s  x real time  replans  replan max ms  median ms",
    ]
    for t in timings:
        r, (replan_max, replan_median) = t.run, replan_times(t)
        lines.append(
            f"{t.condition:12s}  ({t.goal[0]:g}, {t.goal[1]:g})  {'reached' if r.success else 'missed':7s}  "
            f"{r.distance_to_goal:6.2f}  {r.run_time:5.1f}  {t.wall:6.2f}  {t.real_time_factor:11.1f}  "
            f"{r.details['adaptation']['plans']:7d}  {replan_max * 1e3:13.1f}  {replan_median * 1e3:9.1f}"
        )
    sim, wall = (totals(timings)[k] for k in ("simulated", "wall"))
    worst_replan = max(replan_times(t)[0] for t in timings)
    duration = primitive_duration(library)
    rtf = sim / wall if wall > 0 else float("inf")
    replan_verdict = "met" if worst_replan < duration else "MISSED"
    lines.append(
        f"navigate: {sim:.1f} s simulated in {wall:.1f} s wall = {rtf:.1f}x real time (target "
        f"{NAVIGATE_TARGET_RTF:g}x: {'met' if rtf >= NAVIGATE_TARGET_RTF else 'MISSED'}); slowest replanning step "
        f"{worst_replan * 1e3:.1f} ms against a {duration:g} s primitive ({replan_verdict})"
    )
    body = {"library": library_name, "adapt": adapt, **document(timings, duration)}
    return Measured("navigate", 1, lines, body)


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
