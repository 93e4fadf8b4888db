"""``mplog bench dwa`` and ``mplog bench mppi`` (``dwa_bench``, ``mppi_bench``): baseline runs timed against the
simulated clock.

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
from mplog.bench.navigate import FAULT_SETS, GOALS
from mplog.bench.record import Measured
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


def dwa_bench(world: World, robot: Robot, time_limit: float, localization: Localization) -> Measured:
    """``mplog bench dwa``: the DWA baseline to both lab goals, healthy and under the paper's caps; a line per run
    with its control cycle times against the period."""
    from mplog.baseline.dwa import DwaSettings
    from mplog.progress import task

    with task("bench dwa (runs)", total=len(FAULT_SETS) * len(GOALS)) as advance:
        timings = benchmark_dwa(
            world, robot, FAULT_SETS, GOALS, localization=localization, time_limit=time_limit,
            on_run=lambda _: advance(1),
        )  # fmt: skip
    period = DwaSettings.for_robot(robot).sim_period
    lines = [
        f"dwa baseline, {localization}; control period {period * 1e3:g} ms",
        "condition     goal      result   dist m  sim s  wall s  x real time  cycles  mean ms  max ms  end",
    ]
    for t in timings:
        r, cycle = t.run, t.run.details["cycle_time"]
        lines.append(
            f"{_run_cells(t)}  {t.real_time_factor:11.1f}  "
            f"{r.details['cycles']:6d}  {cycle['mean'] * 1e3:7.2f}  {cycle['max'] * 1e3:6.1f}  {r.end_reason}"
        )
    sim, wall = (totals(timings)[k] for k in ("simulated", "wall"))
    slowest = slowest_cycle(timings)
    lines.append(
        f"dwa: {sim:.1f} s simulated in {wall:.1f} s wall = {sim / wall:.1f}x real time; slowest control cycle "
        f"{slowest * 1e3:.1f} ms against the {period * 1e3:g} ms period ({'within' if slowest < period else 'OVER'})"
    )
    return Measured("dwa", 1, lines, {"localization": localization, **document(timings, period)})


def mppi_bench(
    world: World, robot: Robot, time_limit: float, localization: Localization, batch_size: int, stop_tolerance: float
) -> Measured:
    """``mplog bench mppi``: Nav2 with MPPI to both lab goals, healthy and under the paper's caps; a line per run
    with its cycle times, then the pooled cycle times against the control period."""
    from mplog.baseline.mppi import run_mppi
    from mplog.baseline.mppi.settings import MppiSettings
    from mplog.progress import task

    calibration = default_calibration(robot)
    settings = MppiSettings.for_robot(robot, calibration.track_scale, batch_size=batch_size)
    with task("bench mppi (runs)", total=len(FAULT_SETS) * len(GOALS)) as advance:
        timings = time_runs(
            lambda t: run_mppi(
                t, localization=localization, settings=settings, calibration=calibration, stop_tolerance=stop_tolerance
            ),
            world, robot, FAULT_SETS, GOALS, time_limit=time_limit, on_run=lambda _: advance(1),
        )  # fmt: skip
    period_ms = settings.controller_period * 1e3
    lines = [
        f"mppi baseline, {localization}, stopping within {stop_tolerance:g} m; "
        f"batch {settings.batch_size} x {settings.time_steps} steps; "
        f"control period {period_ms:g} ms; the simulation holds still while the stack computes",
        "condition     goal      result   dist m  sim s  wall s  x real time  cycles  median ms  p99 ms  cpu ms  "
        "recoveries  end",
    ]
    for t in timings:
        r, c = t.run, t.run.details["cycle_time"]
        lines.append(
            f"{_run_cells(t)}  {t.real_time_factor:11.2f}  "
            f"{c['cycles']:6d}  {c['median'] * 1e3:9.1f}  {c['p99'] * 1e3:6.1f}  {c['cpu_median'] * 1e3:6.1f}  "
            f"{len(r.details['recoveries']):10d}  {r.end_reason}"
            f"{f', {r.collision_samples} collision samples' if r.collided else ''}"
        )
    wall = np.concatenate([t.run.details["cycle_time"]["wall_seconds"] for t in timings]) * 1e3
    cpu = np.concatenate([t.run.details["cycle_time"]["cpu_seconds"] for t in timings]) * 1e3
    sim, total = (totals(timings)[k] for k in ("simulated", "wall"))
    lines.append(
        f"mppi: {len(wall)} control cycles, wall median {np.median(wall):.1f} ms, "
        f"p99 {np.percentile(wall, 99):.1f} ms; "
        f"CPU median {np.median(cpu):.1f} ms, p99 {np.percentile(cpu, 99):.1f} ms, against the {period_ms:g} ms period "
        f"({'within' if np.percentile(cpu, 99) < period_ms else 'OVER'} it by CPU time); "
        f"{sim:.1f} s simulated in {total:.1f} s wall = {sim / total:.2f}x real time"
    )
    body = {"localization": localization, "batch_size": settings.batch_size, "time_steps": settings.time_steps}
    return Measured("mppi", 1, lines, {**body, **document(timings, settings.controller_period)})


def _run_cells(t: TimedRun) -> str:
    """The cells every baseline's line starts with: condition, goal, result, distance, simulated and wall time."""
    r = t.run
    return (
        f"{t.condition:12s}  {f'({t.goal[0]:g}, {t.goal[1]:g})':8s}  {'reached' if r.success else 'missed':7s}  "
        f"{r.distance_to_goal:6.3f}  {r.run_time:5.1f}  {t.wall:6.2f}"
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
