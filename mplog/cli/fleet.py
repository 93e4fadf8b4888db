"""``mplog fleet ...``: many robots' logs on a Dask cluster, each robot's degradation tracked over days."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mplog.cli import options
from mplog.cli.app import app

fleet_app = typer.Typer(
    help="A fleet, not a robot: extract many logs on a Dask cluster, report each robot's degradation over time.",
    no_args_is_help=True,
    context_settings={"help_option_names": ["-h", "--help"]},
)
app.add_typer(fleet_app, name="fleet")


@fleet_app.command("extract")
def fleet_extract(
    logs: Annotated[
        list[Path], typer.Argument(help="Bags, folders searched recursively (FLEET/ROBOT/...), or manifest CSVs.")
    ],
    output: Annotated[Path, typer.Option("--output", "-o", help="The fleet folder (results, one folder per log).")],
    robot_name: Annotated[
        str | None,
        typer.Option("--robot-name", help="The robot of logs that neither a manifest nor a ROBOT/ folder names."),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option("--workers", help="Worker processes of the local Dask cluster, one thread each (default: cores)."),
    ] = None,
    scheduler: str | None = options.SCHEDULER,
    cmd_topic: Annotated[str | None, typer.Option("--cmd-topic", help="Velocity command topic of the bags.")] = None,
    pose_topic: Annotated[
        str | None, typer.Option("--pose-topic", help="Use this localization topic instead of lidar odometry.")
    ] = None,
    bootstrap: Annotated[int, typer.Option("--bootstrap", help="Bootstrap refits behind each uncertainty.")] = 200,
    robot: str = options.ROBOT,
    seed: int = options.SEED,
    localization: str = options.LOG_LOCALIZATION,
) -> None:
    """Extract and estimate every new or changed log, one Dask task per log; logs already done are skipped."""
    from mplog.errors import InputError
    from mplog.fleet.extract import fleet_extract as run_extract
    from mplog.fleet.inputs import collect_logs
    from mplog.fleet.store import FleetSettings
    from mplog.robot import Robot

    if bootstrap < 10:
        raise InputError(f"--bootstrap {bootstrap}: give at least 10 refits")
    Robot.load(robot)
    options.input_options(None, cmd_topic, pose_topic, "auto", None, "base_link", localization)  # checks the values
    fleet = collect_logs(logs, robot_name)
    settings = FleetSettings(robot, cmd_topic, pose_topic, bootstrap, seed, localization)
    result = run_extract(fleet, output, settings, workers, scheduler)
    typer.echo(result.describe())


@fleet_app.command("report")
def fleet_report(
    fleet_dir: Annotated[Path, typer.Argument(help="A fleet folder made by mplog fleet extract.")],
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="Report folder (default: FLEET_DIR/report).")
    ] = None,
    reference_logs: Annotated[
        int, typer.Option("--reference-logs", help="Each robot's first logs that make its healthy reference.")
    ] = 2,
    robot: str = options.ROBOT,
) -> None:
    """Each robot's degradation over its logs against its healthy reference: alerts, onsets, figures."""
    from mplog.fleet.report import make_fleet_report, summary_lines
    from mplog.robot import Robot

    out = output if output is not None else fleet_dir / "report"
    histories = make_fleet_report(fleet_dir, out, Robot.load(robot), reference_logs)
    typer.echo(f"{out / 'fleet.md'}: " + "; ".join(summary_lines(histories, reference_logs)))


@fleet_app.command("library")
def fleet_library(
    fleet_dir: Annotated[Path, typer.Argument(help="A fleet folder made by mplog fleet extract.")],
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="Library folder (default: FLEET_DIR/libraries).")
    ] = None,
    shared: Annotated[
        bool, typer.Option("--shared", help="Also the fleet's shared library of every robot's primitives.")
    ] = False,
    clusters: Annotated[
        int | None, typer.Option("--clusters", help="Aim each library at about this many clusters (default: median).")
    ] = None,
    robot: str = options.ROBOT,
    seed: int = options.SEED,
) -> None:
    """One motion primitive library per robot from all its logs (provenance per log), optionally the fleet's."""
    from mplog.fleet.library import fleet_libraries
    from mplog.primitives.cluster import ClusterSettings
    from mplog.robot import Robot

    out = output if output is not None else fleet_dir / "libraries"
    made = fleet_libraries(fleet_dir, out, Robot.load(robot), ClusterSettings(clusters=clusters, seed=seed), shared)
    for name, library in made.items():
        typer.echo(f"{out / (name + '.json')}: {len(library)} clusters of {library.member_count} MPs")
