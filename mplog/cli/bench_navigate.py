"""``mplog bench navigate`` and ``mplog bench consistency``: adaptive navigation's speed, and the CCDMP thresholds."""

from __future__ import annotations

from pathlib import Path

import typer

from mplog.cli import options
from mplog.cli.bench import bench

LIBRARY = typer.Option(
    None, "--library", help="Library to navigate with (mplog.library); default the designed library of the robot."
)
NO_ADAPT = typer.Option(False, "--no-adapt", help="Replan after every primitive but never vote (for comparison).")
HEALTHY_LIBRARY = typer.Option(..., "--library", help="A library learned on a healthy robot (mplog.library).")
WORLDS = typer.Option("lab,open", "--worlds", help="Comma-separated worlds to plan in.")
PAIRS = typer.Option(30, "--pairs", help="Random start/goal pairs per world.")
PAIRS_SEED = typer.Option(1, "--seed", help="Seed of the random start/goal pairs.")


def _library(path: Path | None, robot: str):  # -> mplog.primitives.library.Library
    from mplog.primitives.kinematic import designed_library
    from mplog.primitives.library import Library
    from mplog.robot import Robot

    return Library.load(path) if path is not None else designed_library(Robot.load(robot))


@bench.command("navigate")
def bench_navigate(
    library: Path = LIBRARY,
    world: str = options.WORLD,
    robot: str = options.ROBOT,
    time_limit: float = options.TIME_LIMIT,
    no_adapt: bool = NO_ADAPT,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """Adaptive navigation to (3, 2) and (3, -2), healthy and under the paper's caps: speed and replanning time."""
    from mplog.adapt.navigate import NavigatorSettings
    from mplog.bench.navigate import (
        FAULT_SETS,
        GOALS,
        NAVIGATE_TARGET_RTF,
        benchmark_navigate,
        document,
        primitive_duration,
        replan_times,
    )
    from mplog.bench.record import write_bench
    from mplog.progress import task
    from mplog.world import World

    lib = _library(library, robot)
    with task("bench navigate (runs)", total=len(FAULT_SETS) * len(GOALS)) as advance:
        timings = benchmark_navigate(
            lib,
            World.load(world),
            time_limit=time_limit,
            settings=NavigatorSettings(adapt=not no_adapt),
            on_run=lambda _: advance(1),
        )
    typer.echo(
        f"library: {library or 'designed'} ({len(lib.enabled_exemplars())} enabled clusters); ground truth; "
        f"{'no adaptation (replanning only)' if no_adapt else 'adapting'}"
    )
    typer.echo("condition     goal      result   dist m  sim s  wall s  x real time  replans  replan max ms  median ms")
    for t in timings:
        r, (replan_max, replan_median) = t.run, replan_times(t)
        typer.echo(
            f"{t.condition:12s}  ({t.goal[0]:g}, {t.goal[1]:g})  {'reached' if r.success else 'missed':7s}  "
            f"{r.distance_to_goal:6.2f}  {r.run_time:5.1f}  {t.wall:6.2f}  {t.real_time_factor:11.1f}  "
            f"{r.details['adaptation']['plans']:7d}  {replan_max * 1e3:13.1f}  {replan_median * 1e3:9.1f}"
        )
    sim = sum(t.run.run_time for t in timings)
    wall = sum(t.wall for t in timings)
    worst_replan = max(replan_times(t)[0] for t in timings)
    duration = primitive_duration(lib)
    rtf = sim / wall if wall > 0 else float("inf")
    replan_verdict = "met" if worst_replan < duration else "MISSED"
    typer.echo(
        f"navigate: {sim:.1f} s simulated in {wall:.1f} s wall = {rtf:.1f}x real time (target "
        f"{NAVIGATE_TARGET_RTF:g}x: {'met' if rtf >= NAVIGATE_TARGET_RTF else 'MISSED'}); slowest replanning step "
        f"{worst_replan * 1e3:.1f} ms against a {duration:g} s primitive ({replan_verdict})"
    )
    if output is not None:
        library_name = str(library) if library is not None else "designed"
        body = {"library": library_name, "adapt": not no_adapt, **document(timings, duration)}
        write_bench(output, "navigate", 1, body)


@bench.command("consistency")
def bench_consistency(
    library: Path = HEALTHY_LIBRARY,
    worlds: str = WORLDS,
    pairs: int = PAIRS,
    seed: int = PAIRS_SEED,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """The healthy robot's end-pose errors replaying a healthy library's plans: where the CCDMP thresholds come from."""
    import numpy as np

    from mplog.adapt.consistency import PERCENTILE
    from mplog.bench.consistency import StepErrors, measure_errors
    from mplog.bench.record import write_bench
    from mplog.primitives.library import Library
    from mplog.progress import task
    from mplog.world import World

    lib = Library.load(library)
    names = [w.strip() for w in worlds.split(",") if w.strip()]
    measured = []
    with task("bench consistency (plans)", total=pairs * len(names)) as advance:
        for name in names:
            measured.append(measure_errors(lib, World.load(name), pairs=pairs, seed=seed, on_progress=advance))
    errors = StepErrors(
        np.concatenate([m.xy for m in measured]),
        np.concatenate([m.yaw for m in measured]),
        np.concatenate([m.first for m in measured]),
        np.concatenate([m.cluster for m in measured]),
        sum(m.plans for m in measured),
        np.concatenate([m.distances_to_goal for m in measured]),
    )
    typer.echo(f"{errors.plans} plans, {len(errors.xy)} steps replayed open loop on the healthy robot ({worlds})")
    typer.echo("steps     percentile  xy m    yaw rad")
    table = []
    for which in ("all", "first", "chained"):
        for q in (50.0, 90.0, 95.0, 99.0, 100.0):
            xy, yaw = errors.percentile(q, which)
            table.append({"steps": which, "percentile": q, "xy": xy, "yaw": yaw})
            typer.echo(f"{which:8s}  {q:10g}  {xy:6.3f}  {yaw:7.3f}")
    xy, yaw = errors.percentile(PERCENTILE)
    xy_t, yaw_t = np.ceil(xy * 100) / 100, np.ceil(yaw * 100) / 100
    failing = float(np.mean((errors.xy > xy_t) | (errors.yaw > yaw_t)))
    typer.echo(
        f"consistency: {PERCENTILE:g}th percentile {xy:.3f} m, {yaw:.3f} rad -> thresholds {xy_t:.2f} m, "
        f"{yaw_t:.2f} rad (rounded up); {failing:.1%} of these healthy steps fail them; plans came to rest a median "
        f"{np.median(errors.distances_to_goal):.2f} m from their goals"
    )
    if output is not None:
        body = {"library": str(library), "worlds": names, "pairs": pairs, "seed": seed, "plans": errors.plans}
        body |= {"steps": len(errors.xy), "percentiles": table, "threshold_percentile": PERCENTILE}
        body |= {"thresholds": {"xy": xy_t, "yaw": yaw_t}, "failing": failing}
        write_bench(output, "consistency", 1, body)
