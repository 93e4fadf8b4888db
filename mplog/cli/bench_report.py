"""``mplog bench report``: the degradation estimates against the truth on synthesized logs with known faults."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mplog.cli import options
from mplog.cli.bench import bench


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

    import numpy as np
    from rich.console import Console

    from mplog.bench.record import write_bench
    from mplog.bench.report import CAP_TOLERANCE, CASES, RATIO_TOLERANCE, validate
    from mplog.progress import task
    from mplog.report.verdict import Thresholds
    from mplog.robot import Robot
    from mplog.world import World

    err = Console(stderr=True, highlight=False, soft_wrap=True)
    start = time.perf_counter()
    with task("bench report (logs)", total=1 + len(CASES) + healthy) as advance:

        def on_case(text: str) -> None:
            err.print(f"bench report: {text}")
            if text.endswith("pass") or "FAIL" in text:
                advance(1)

        result = validate(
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
    wall = time.perf_counter() - start

    def cap(e) -> str:
        return "none" if e is None else f"{e.value:.2f} [{e.low:.2f}, {e.high:.2f}]"

    def true_cap(c: float | None) -> str:
        return "none" if c is None else f"{c:g}"

    typer.echo(
        f"{'case':16} {'cap L est (truth)':28} {'cap R est (truth)':28} {'ratio est (truth)':22} track  gain   result"
    )
    for c in result.cases:
        e, t = c.estimates, c.truth
        ratio_error = 100 * (e.radius_ratio.value / t.radius_ratio - 1)
        typer.echo(
            f"{c.name:16} {cap(e.left.cap) + ' (' + true_cap(t.left_cap) + ')':28} "
            f"{cap(e.right.cap) + ' (' + true_cap(t.right_cap) + ')':28} "
            f"{e.radius_ratio.value:.3f} ({t.radius_ratio:.3f}) {ratio_error:+5.1f}%"
            f"  {e.track_scale.value:.3f}  {e.speed_gain.value:.3f}  {'pass' if c.passed else 'FAIL'}"
        )
        typer.echo(f"    verdict: {c.verdict.sentence}")
        for problem in c.problems:
            typer.echo(f"    problem: {problem}")
    th = Thresholds()
    typer.echo(f"healthy logs (seeds {', '.join(str(s) for s, _ in result.healthy)}): spread of the estimates")
    for label, get, tol in (
        ("radius ratio", lambda d: d.radius_ratio.value, th.radius_ratio),
        ("track scale", lambda d: d.track_scale.value, th.track_scale),
        ("speed gain", lambda d: d.speed_gain.value, th.speed_gain),
    ):
        values = np.array([get(d) for _, d in result.healthy])
        spread = values.max() / values.min() - 1.0
        typer.echo(
            f"    {label:13} {values.min():.4f} to {values.max():.4f}: largest healthy-to-healthy change "
            f"{100 * spread:.2f}% (threshold {100 * tol:g}%)"
        )
    saturated = sum(d.left.saturated + d.right.saturated for _, d in result.healthy)
    typer.echo(f"    saturation found on {saturated} of {2 * len(result.healthy)} healthy sides")
    if output is not None:
        write_bench(
            output,
            "report",
            1,
            {
                "duration": duration,
                "azimuth_step": azimuth_step,
                "seed": seed,
                "wall_seconds": wall,
                "cases": [
                    {
                        "name": c.name,
                        "seed": c.seed,
                        "truth": c.truth.to_dict(),
                        "estimates": c.estimates.to_dict(),
                        "verdict": c.verdict.to_dict(),
                        "problems": c.problems,
                    }
                    for c in result.cases
                ],
                "healthy": [{"seed": s, "estimates": d.to_dict()} for s, d in result.healthy],
            },
        )
    passed = sum(c.passed for c in result.cases)
    typer.echo(
        f"bench report: {passed}/{len(result.cases)} cases pass (verdict names the fault, caps within "
        f"{100 * CAP_TOLERANCE:g}%, radius ratio within {100 * RATIO_TOLERANCE:g}%); {duration:g} s logs at "
        f"{azimuth_step:g} deg azimuth, {wall:.0f} s wall"
    )
