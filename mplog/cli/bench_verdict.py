"""``mplog bench verdict``: false alarms, misses and inconclusive verdicts over many seeded logs, by length."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mplog.cli import options
from mplog.cli.bench import bench


@bench.command("verdict")
def bench_verdict(
    workdir: Annotated[
        Path, typer.Option("--workdir", help="Folder that caches each log's estimates (a rerun judges them again).")
    ] = Path("bench-verdict"),
    durations: Annotated[str, typer.Option("--durations", help="Comma-separated log lengths (s).")] = "20,60,200",
    count: Annotated[int, typer.Option("--count", help="Healthy logs, and faulty logs, per length.")] = 20,
    bootstrap: Annotated[int, typer.Option("--bootstrap", help="Bootstrap refits behind each interval.")] = 200,
    robot: str = options.ROBOT,
    world: str = options.WORLD,
    output: Path | None = options.BENCH_OUTPUT,
) -> None:
    """Judge seeded healthy and faulty logs of each length; print how often the verdict is right, wrong or unsure."""
    import time

    from mplog.bench.record import write_bench
    from mplog.bench.verdict import FAULTS, measure, rate_table
    from mplog.cli.bench import _floats
    from mplog.errors import InputError
    from mplog.progress import task
    from mplog.report.degradation import DegradationConfig
    from mplog.robot import Robot
    from mplog.world import World

    lengths = tuple(_floats(durations, "--durations"))
    if count < 1:
        raise InputError(f"--count {count}: give at least 1")
    start = time.process_time()
    with task("bench verdict (logs)", total=len(lengths) * 2 * count) as advance:
        outcomes = measure(
            workdir,
            Robot.load(robot),
            World.load(world),
            durations=lengths,
            count=count,
            config=DegradationConfig(bootstrap=bootstrap),
            on_log=lambda text: advance(1),
        )
    cpu = time.process_time() - start
    typer.echo("\n".join(rate_table(outcomes)))
    typer.echo(
        f"faults (in turn): {', '.join(FAULTS)}; references: one healthy log per length; "
        f"{cpu:.0f} s CPU (estimates cached in {workdir})"
    )
    if output is not None:
        write_bench(
            output,
            "verdict",
            1,
            {
                "durations": list(lengths),
                "count": count,
                "bootstrap": bootstrap,
                "cpu_seconds": cpu,
                "table": rate_table(outcomes),
                "verdicts": [
                    {
                        "duration": o.duration,
                        "condition": o.condition,
                        "seed": o.seed,
                        "baseline": o.baseline,
                        "kind": o.kind,
                        "verdict": o.verdict.to_dict(),
                    }
                    for o in outcomes
                ],
            },
        )
