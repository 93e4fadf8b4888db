"""``mplog library``: look at a library, make a designed one, export one to other planners."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from mplog.cli import options
from mplog.cli.app import app
from mplog.defaults import DEFAULT_SAMPLE_DT, DEFAULT_SAMPLES, DEFAULT_SPEEDS, DEFAULT_TURN_RATES, EXPORT_FORMATS

library_app = typer.Typer(help="Show, design and export motion primitive libraries.", no_args_is_help=True)
app.add_typer(library_app, name="library")


def _numbers(text: str, what: str) -> list[float]:
    from mplog.errors import ConfigError

    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ConfigError(f"{what} '{text}': give comma-separated numbers, e.g. -0.3,0,0.5,1.0") from None


@library_app.command("show")
def show(
    library_file: Annotated[Path, typer.Argument(help="Library file (format mplog.library).")],
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Also draw every exemplar's path from the origin to this PNG.")
    ] = None,
) -> None:
    """A table of the clusters: id, mean command, end pose, members, spread of their end poses, votes, state."""
    from rich import box
    from rich.console import Console
    from rich.table import Table

    from mplog.primitives.library import Library

    library = Library.load(library_file)
    sources = library.provenance.get("sources", [])
    table = Table(
        title=f"{library_file}: {library.kind} library for {library.robot.name}, "
        f"{library.member_count} MPs from {len(sources)} source(s)",
        box=box.SIMPLE_HEAD,
        padding=(0, 0, 0, 1),
        pad_edge=False,
    )
    headers = ("id", "v, w", "end x, y, yaw", "MPs", "spread", "max d", "votes", "state")
    for name in headers:
        table.add_column(name, justify="right")
    for c in sorted(library.clusters, key=lambda c: c.id):
        v, w = c.exemplar.commands.mean(axis=0)
        x, y, yaw = c.exemplar.end_pose
        sx, sy, syaw = c.spread
        table.add_row(
            str(c.id),
            f"{v:+.2f} {w:+.2f}",
            f"{x:+.2f} {y:+.2f} {math.degrees(yaw):+.0f}°",
            str(len(c.members)),
            f"{math.hypot(sx, sy):.3f} m {math.degrees(syaw):.1f}°",
            f"{c.max_distance:.2f}",
            str(c.votes),
            "candidate" if c.candidate else ("enabled" if c.enabled else "disabled"),
        )
    Console().print(table)
    enabled = len(library.enabled_exemplars())
    typer.echo(
        "v (m/s), w (rad/s): mean command; end pose in m and degrees; spread: RMS of the members' end poses about "
        "the exemplar's; max d: feature distance of the farthest member"
    )
    line = f"{len(library)} clusters, {enabled} enabled, {len(library.candidates())} candidates"
    if plot is not None:
        from mplog.primitives.plot import plot_library

        line += f"; plot -> {plot_library(library, plot)}"
    typer.echo(line)


@library_app.command("from-kinematics")
def from_kinematics(
    output: Annotated[Path, typer.Option("--output", "-o", help="Library file to write.")] = Path(
        "designed_library.json"
    ),
    robot: str = options.ROBOT,
    speeds: Annotated[
        str, typer.Option("--speeds", help="Linear speeds of the grid, m/s, comma-separated.")
    ] = ",".join(f"{v:g}" for v in DEFAULT_SPEEDS),
    turn_rates: Annotated[
        str, typer.Option("--turn-rates", help="Yaw rates of the grid, rad/s, comma-separated.")
    ] = ",".join(f"{w:g}" for w in DEFAULT_TURN_RATES),
    samples: Annotated[
        int, typer.Option("--samples", help="Samples K per primitive, as extracted MPs.")
    ] = DEFAULT_SAMPLES,
    sample_dt: Annotated[float, typer.Option("--dt", help="Seconds per sample.")] = DEFAULT_SAMPLE_DT,
) -> None:
    """A designed library: control-sampled primitives of the nominal unicycle model over a v, w grid."""
    from mplog.primitives.kinematic import designed_library
    from mplog.robot import Robot

    library = designed_library(
        Robot.load(robot), _numbers(speeds, "--speeds"), _numbers(turn_rates, "--turn-rates"), samples, sample_dt
    )
    library.save(output)
    typer.echo(f"{len(library)} control-sampled primitives ({samples} x {sample_dt:g} s) -> {output}")


@library_app.command("export")
def export(
    library_file: Annotated[Path, typer.Argument(help="Library file (format mplog.library).")],
    fmt: Annotated[str, typer.Option("--format", help=f"Target planner: {' or '.join(EXPORT_FORMATS)}.")],
    output: Annotated[Path, typer.Option("--output", "-o", help="File to write (.json for nav2, .mprim for sbpl).")],
    resolution: float = options.RESOLUTION,
    headings: Annotated[int, typer.Option("--headings", help="Lattice headings (a multiple of 8 for nav2).")] = 16,
) -> None:
    """Export the enabled exemplars as a Nav2 Smac State Lattice or SBPL .mprim primitives file."""
    from mplog.primitives.export import export_library
    from mplog.primitives.library import Library

    report = export_library(Library.load(library_file), output, fmt, resolution, headings)
    dropped = f", left out {len(report.dropped)} that snap to no motion" if report.dropped else ""
    typer.echo(
        f"{report.exemplars} exemplars x {report.headings} headings = {report.primitives} {fmt} primitives{dropped}; "
        f"largest snapping error {report.max_position_error * 100:.1f} cm, "
        f"{math.degrees(report.max_heading_error):.1f} deg -> {output}"
    )
