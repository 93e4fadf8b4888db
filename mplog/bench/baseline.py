"""``mplog bench dwa`` and ``mplog bench mppi``'s workload: baseline runs timed against the simulated clock.

Each run drives one goal under one fault set and reports its wall time against the simulated time (its
real-time factor) and how long the navigator's control cycles took against the 50 ms control period a
real robot gives them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from mplog.baseline.calibration import default_calibration
from mplog.baseline.navigator import Localization, run_dwa
from mplog.bench.timed_runs import TimedRun, time_runs, totals
from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.world import World


def benchmark_dwa(
    world: World,
    robot: Robot,
    conditions: Mapping[str, Faults],
    goals: Sequence[tuple[float, float]],
    localization: Localization = "wheel-odometry",
    time_limit: float = 20.0,
    on_run: Callable[[TimedRun], None] | None = None,
) -> list[TimedRun]:
    """The DWA baseline to every goal under every condition; the calibration is loaded (or measured) once,
    outside the timings."""
    calibration = default_calibration(robot)
    return time_runs(
        lambda task: run_dwa(task, localization=localization, calibration=calibration),
        world,
        robot,
        conditions,
        goals,
        time_limit,
        on_run,
    )


def document(timings: Sequence[TimedRun], period: float) -> dict[str, Any]:
    """The runs of ``mplog bench dwa/mppi --output``: per run its result and cycle times (without every cycle's),
    then the totals, and where the runs kept every cycle's time (MPPI) their pooled median and 99th percentile."""
    runs = [
        {
            **t.record(),
            "end_reason": t.run.end_reason,
            "cycle_time": {k: v for k, v in t.run.details["cycle_time"].items() if not k.endswith("_seconds")},
        }
        for t in timings
    ]
    body: dict[str, Any] = {
        "runs": runs,
        "period": period,
        **totals(timings),
        "slowest_cycle": slowest_cycle(timings),
    }
    if all("cpu_seconds" in t.run.details["cycle_time"] for t in timings):
        pooled = {}
        for clock in ("wall", "cpu"):
            seconds = np.concatenate([t.run.details["cycle_time"][f"{clock}_seconds"] for t in timings])
            pooled[clock] = {"cycles": len(seconds), "median": float(np.median(seconds))}
            pooled[clock]["p99"] = float(np.percentile(seconds, 99))
        body["pooled_cycles"] = pooled
    return body


def slowest_cycle(timings: Sequence[TimedRun]) -> float:
    """Seconds of the slowest control cycle of all the runs."""
    return max(float(t.run.details["cycle_time"]["max"]) for t in timings)


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench dwa`` and ``mplog bench mppi``: real-time factor, control cycle times
    (pooled median and 99th percentile where every cycle was kept, else the slowest) against the period."""
    reached = sum(r["success"] for r in doc["runs"])
    text = f"{doc['simulated'] / doc['wall']:.1f}x real time; "
    pooled = doc.get("pooled_cycles")
    if pooled:
        text += (
            f"cycle CPU median {pooled['cpu']['median'] * 1e3:.1f} ms, p99 {pooled['cpu']['p99'] * 1e3:.1f} ms "
            f"(wall {pooled['wall']['median'] * 1e3:.1f} / {pooled['wall']['p99'] * 1e3:.1f} ms)"
        )
    else:
        text += f"slowest cycle {doc['slowest_cycle'] * 1e3:.1f} ms"
    text += f" against the {doc['period'] * 1e3:g} ms period"
    return text + f"; {reached} of {len(doc['runs'])} runs reached the goal"
