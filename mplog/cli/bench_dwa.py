"""``mplog bench dwa``: the normal-navigation baseline's speed (real-time factor, control cycle time)."""

from __future__ import annotations

from pathlib import Path

import typer

from mplog.cli import options
from mplog.cli.bench import bench


@bench.command("dwa")
def bench_dwa(
    world: str = options.WORLD,
    robot: str = options.ROBOT,
    time_limit: float = options.TIME_LIMIT,
    localization: str = options.LOCALIZATION,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """The DWA baseline to (3, 2) and (3, -2), healthy and under the paper's caps: real-time factor and cycle time."""
    from mplog.baseline.dwa import DwaSettings
    from mplog.bench.baseline import benchmark_dwa, document, slowest_cycle
    from mplog.bench.navigate import FAULT_SETS, GOALS
    from mplog.bench.record import write_bench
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
    period = DwaSettings.for_robot(Robot.load(robot)).sim_period
    typer.echo(f"dwa baseline, {localization}; control period {period * 1e3:g} ms")
    typer.echo("condition     goal      result   dist m  sim s  wall s  x real time  cycles  mean ms  max ms  end")
    for t in timings:
        r, cycle = t.run, t.run.details["cycle_time"]
        typer.echo(
            f"{t.condition:12s}  {f'({t.goal[0]:g}, {t.goal[1]:g})':8s}  {'reached' if r.success else 'missed':7s}  "
            f"{r.distance_to_goal:6.3f}  {r.run_time:5.1f}  {t.wall:6.2f}  {t.real_time_factor:11.1f}  "
            f"{r.details['cycles']:6d}  {cycle['mean'] * 1e3:7.2f}  {cycle['max'] * 1e3:6.1f}  {r.end_reason}"
        )
    sim = sum(t.run.run_time for t in timings)
    wall = sum(t.wall for t in timings)
    slowest = slowest_cycle(timings)
    typer.echo(
        f"dwa: {sim:.1f} s simulated in {wall:.1f} s wall = {sim / wall:.1f}x real time; slowest control cycle "
        f"{slowest * 1e3:.1f} ms against the {period * 1e3:g} ms period ({'within' if slowest < period else 'OVER'})"
    )
    if output is not None:
        write_bench(output, "dwa", 1, {"localization": localization, **document(timings, period)})
