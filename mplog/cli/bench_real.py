"""``mplog bench real``: extraction on real robots' recordings, the lidar against the wheel odometry."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mplog.cli import options
from mplog.cli.bench import bench

REALDATA = Path(__file__).resolve().parents[2].parent / "shared" / "realdata"
"""Recordings of real robots beside the checkout, where they are."""


@bench.command("real")
def bench_real(
    folder: Annotated[
        Path | None,
        typer.Option("--folder", help="A folder of recordings (bags, rosbag2 folders; default: ../shared/realdata)."),
    ] = None,
    output: Path | None = options.BENCH_OUTPUT,
) -> None:
    """Per recording with a lidar and wheel odometry: the lidar alone and fused against the odometry (path, turning,
    ATE), scans used, primitives per 10 s of motion, wall time; and every planar scan matcher compared."""
    from mplog.bench.real import benchmark_real, row, verdicts
    from mplog.bench.record import write_bench
    from mplog.errors import InputError

    where = folder if folder is not None else REALDATA
    if not where.is_dir():
        raise InputError(f"{where}: no such folder of recordings; name one with --folder")
    found = benchmark_real(where)
    for rec in found:
        if "left_out" in rec:
            typer.echo(f"{rec['recording']}: left out ({rec['left_out']})")
            continue
        met = verdicts(rec)
        typer.echo(f"{rec['recording']} ({rec['scan_topic']}, {rec['odometry_topic']}):")
        for r in rec["runs"]:
            typer.echo(f"  {row(r)}")
        typer.echo("  targets: " + ", ".join(f"{k} {'met' if v else 'MISSED'}" for k, v in met.items()))
        rec["targets"] = met
    if output is not None:
        write_bench(output, "real", 1, {"folder": where.name, "recordings": found})
