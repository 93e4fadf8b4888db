"""``mplog bench mppi``: the Nav2 MPPI baseline's speed (control cycle time, real-time factor) on the lab goals."""

from __future__ import annotations

from pathlib import Path

import typer

from mplog.cli import options
from mplog.cli.bench import bench

BATCH_SIZE = typer.Option(2000, "--batch-size", help="Sampled trajectories per MPPI cycle (Nav2's 2000).")
STOP_TOLERANCE = typer.Option(
    0.25, "--stop-tolerance", help="The goal checker's xy_goal_tolerance (m); success is judged within 0.25 m."
)


@bench.command("mppi")
def bench_mppi(
    world: str = options.WORLD,
    robot: str = options.ROBOT,
    time_limit: float = options.TIME_LIMIT,
    localization: str = options.LOCALIZATION,
    batch_size: int = BATCH_SIZE,
    stop_tolerance: float = STOP_TOLERANCE,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """Nav2 with MPPI to (3, 2) and (3, -2), healthy and under the paper's caps: cycle time and real-time factor."""
    import numpy as np

    from mplog.baseline.mppi import run_mppi
    from mplog.baseline.mppi.settings import MppiSettings
    from mplog.baseline.navigator import default_calibration
    from mplog.bench.baseline import document
    from mplog.bench.navigate import FAULT_SETS, GOALS
    from mplog.bench.record import write_bench
    from mplog.bench.timed_runs import time_runs
    from mplog.progress import task
    from mplog.robot import Robot
    from mplog.world import World

    localization = options.localization_for(localization, "wheel-odometry")
    bot = Robot.load(robot)
    calibration = default_calibration(bot)
    settings = MppiSettings.for_robot(bot, calibration.track_scale, batch_size=batch_size)
    with task("bench mppi (runs)", total=len(FAULT_SETS) * len(GOALS)) as advance:
        timings = time_runs(
            lambda t: run_mppi(
                t,
                localization=localization,
                settings=settings,
                calibration=calibration,
                stop_tolerance=stop_tolerance,
            ),
            World.load(world),
            bot,
            FAULT_SETS,
            GOALS,
            time_limit=time_limit,
            on_run=lambda _: advance(1),
        )
    period_ms = settings.controller_period * 1e3
    typer.echo(
        f"mppi baseline, {localization}, stopping within {stop_tolerance:g} m; "
        f"batch {settings.batch_size} x {settings.time_steps} steps; "
        f"control period {period_ms:g} ms; the simulation holds still while the stack computes"
    )
    typer.echo(
        "condition     goal      result   dist m  sim s  wall s  x real time  cycles  median ms  p99 ms  cpu ms  "
        "recoveries  end"
    )
    for t in timings:
        r, c = t.run, t.run.details["cycle_time"]
        typer.echo(
            f"{t.condition:12s}  {f'({t.goal[0]:g}, {t.goal[1]:g})':8s}  {'reached' if r.success else 'missed':7s}  "
            f"{r.distance_to_goal:6.3f}  {r.run_time:5.1f}  {t.wall:6.2f}  {t.real_time_factor:11.2f}  "
            f"{c['cycles']:6d}  {c['median'] * 1e3:9.1f}  {c['p99'] * 1e3:6.1f}  {c['cpu_median'] * 1e3:6.1f}  "
            f"{len(r.details['recoveries']):10d}  {r.end_reason}"
            f"{f', {r.collision_samples} collision samples' if r.collided else ''}"
        )
    wall = np.concatenate([t.run.details["cycle_time"]["wall_seconds"] for t in timings]) * 1e3
    cpu = np.concatenate([t.run.details["cycle_time"]["cpu_seconds"] for t in timings]) * 1e3
    sim = sum(t.run.run_time for t in timings)
    total = sum(t.wall for t in timings)
    typer.echo(
        f"mppi: {len(wall)} control cycles, wall median {np.median(wall):.1f} ms, "
        f"p99 {np.percentile(wall, 99):.1f} ms; "
        f"CPU median {np.median(cpu):.1f} ms, p99 {np.percentile(cpu, 99):.1f} ms, against the {period_ms:g} ms period "
        f"({'within' if np.percentile(cpu, 99) < period_ms else 'OVER'} it by CPU time); "
        f"{sim:.1f} s simulated in {total:.1f} s wall = {sim / total:.2f}x real time"
    )
    if output is not None:
        body = {"localization": localization, "batch_size": settings.batch_size, "time_steps": settings.time_steps}
        write_bench(output, "mppi", 1, {**body, **document(timings, settings.controller_period)})
