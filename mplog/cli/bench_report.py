"""``mplog bench report``: the degradation estimates against the truth on synthesized logs with known faults."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from mplog.cli import options
from mplog.cli.bench import bench

if TYPE_CHECKING:
    from mplog.bench.report import Validation


@bench.command("report")
def bench_report(
    workdir: Annotated[
        Path, typer.Option("--workdir", help="Folder for the synthesized bags and their extractions.")
    ] = Path("bench-report"),
    duration: Annotated[float, typer.Option("--duration", help="Simulated seconds of teleop per log.")] = 200.0,
    azimuth_step: Annotated[
        float, typer.Option("--azimuth-step", help="Lidar azimuth step in degrees (coarser is faster to synthesize).")
    ] = 0.4,
    healthy: Annotated[
        int, typer.Option("--healthy", help="More healthy logs, for the spread of the estimates over healthy seeds.")
    ] = 0,
    keep_bags: Annotated[bool, typer.Option("--keep-bags", help="Keep the bags (about 3 MB a second of log).")] = False,
    reuse: Annotated[
        bool,
        typer.Option("--reuse", help="Reuse the extractions a previous run with the same settings left in --workdir."),
    ] = False,
    robot: str = options.ROBOT,
    world: str = options.WORLD,
    seed: int = options.SEED,
    output: Annotated[
        Path | None, typer.Option("--output", help="Also write the results as versioned JSON (mplog.bench_report).")
    ] = None,
) -> None:
    """Synthesize a healthy reference and one log per fault, report on each, and print estimate against truth."""
    import time

    from mplog.bench.record import write_bench
    from mplog.bench.report import (
        CAP_TOLERANCE,
        RATIO_TOLERANCE,
        case_lines,
        healthy_spread_lines,
        validation_doc,
    )
    from mplog.report.verdict import Thresholds

    start = time.perf_counter()
    result = _validate(workdir, robot, world, duration, seed, azimuth_step, healthy, keep_bags, reuse)
    wall = time.perf_counter() - start
    for line in [*case_lines(result.cases), *healthy_spread_lines(result.healthy, Thresholds())]:
        typer.echo(line)
    if output is not None:
        write_bench(output, "report", 1, validation_doc(result, duration, azimuth_step, seed, wall))
    passed = sum(c.passed for c in result.cases)
    typer.echo(
        f"bench report: {passed}/{len(result.cases)} cases pass (verdict names the fault, caps within "
        f"{100 * CAP_TOLERANCE:g}%, radius ratio within {100 * RATIO_TOLERANCE:g}%); {duration:g} s logs at "
        f"{azimuth_step:g} deg azimuth, {wall:.0f} s wall"
    )


def _validate(
    workdir: Path,
    robot: str,
    world: str,
    duration: float,
    seed: int,
    azimuth_step: float,
    healthy: int,
    keep_bags: bool,
    reuse: bool,
) -> Validation:
    """``validate`` with a line on stderr per step and a progress bar over the logs."""
    from rich.console import Console

    from mplog.bench.report import CASES, validate
    from mplog.progress import task
    from mplog.robot import Robot
    from mplog.world import World

    err = Console(stderr=True, highlight=False, soft_wrap=True)
    with task("bench report (logs)", total=1 + len(CASES) + healthy) as advance:

        def on_case(text: str) -> None:
            err.print(f"bench report: {text}")
            if text.endswith("pass") or "FAIL" in text:
                advance(1)

        return validate(
            workdir,
            Robot.load(robot),
            World.load(world),
            duration=duration,
            seed=seed,
            azimuth_step=azimuth_step,
            healthy_extra=healthy,
            keep_bags=keep_bags,
            reuse=reuse,
            on_case=on_case,
        )
