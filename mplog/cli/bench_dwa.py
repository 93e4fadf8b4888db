"""``mplog bench dwa``: the normal-navigation baseline's speed (real-time factor, control cycle time)."""

from __future__ import annotations

import typer

from mplog.cli import options
from mplog.cli.bench import bench


@bench.command("dwa")
def bench_dwa(
    world: str = options.WORLD,
    robot: str = options.ROBOT,
    time_limit: float = options.TIME_LIMIT,
    localization: str = options.LOCALIZATION,
) -> None:
    """The DWA baseline to (3, 2) and (3, -2), healthy and under the paper's caps: real-time factor and cycle time."""
    from mplog.bench.baseline import benchmark_dwa
    from mplog.bench.navigate import FAULT_SETS, GOALS
    from mplog.progress import task
    from mplog.robot import Robot
    from mplog.world import World

    localization = options.localization_for(localization, "wheel-odometry")
    with task("bench dwa (runs)", total=len(FAULT_SETS) * len(GOALS)) as advance:
        timings = benchmark_dwa(
            World.load(world),
            Robot.load(robot),
            FAULT_SETS,
            GOALS,
            localization=localization,  # type: ignore[arg-type]
            time_limit=time_limit,
            on_run=lambda _: advance(1),
        )
    typer.echo(f"dwa baseline, {localization}; control period 50 ms")
    typer.echo("condition     goal      result   dist m  sim s  wall s  x real time  cycles  mean ms  max ms  end")
    for t in timings:
        r = t.run
        typer.echo(
            f"{t.condition:12s}  {f'({t.goal[0]:g}, {t.goal[1]:g})':8s}  {'reached' if r.success else 'missed':7s}  "
            f"{r.distance_to_goal:6.3f}  {r.run_time:5.1f}  {t.wall:6.2f}  {t.real_time_factor:11.1f}  "
            f"{r.details['cycles']:6d}  {t.cycle_mean * 1e3:7.2f}  {t.cycle_max * 1e3:6.1f}  {r.end_reason}"
        )
    sim = sum(t.run.run_time for t in timings)
    wall = sum(t.wall for t in timings)
    slowest = max(t.cycle_max for t in timings)
    typer.echo(
        f"dwa: {sim:.1f} s simulated in {wall:.1f} s wall = {sim / wall:.1f}x real time; slowest control cycle "
        f"{slowest * 1e3:.1f} ms against the 50 ms period ({'within' if slowest < 0.05 else 'OVER'})"
    )
