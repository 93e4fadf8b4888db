"""``mplog report LOG [--reference HEALTHY_LOG] --output DIR``: what is wrong with the robot, from its log."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mplog.cli import options
from mplog.cli.app import app


@app.command()
def report(
    log: Annotated[
        Path, typer.Argument(help="The log: a bag (.mcap, .db3, .bag, rosbag2 folder) or an extract output folder.")
    ],
    reference: Annotated[
        Path | None,
        typer.Option(
            "--reference", help="A healthy log of the same robot (bag or extract folder) to state every change against."
        ),
    ] = None,
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="Report folder (default: <log name>-report).")
    ] = None,
    robot: str = options.ROBOT,
    truth: Annotated[
        bool,
        typer.Option(
            "--truth/--no-truth",
            help="Show the simulator's truth of a synthesized bag beside the estimates, in a section of its own.",
        ),
    ] = True,
    bootstrap: Annotated[int, typer.Option("--bootstrap", help="Bootstrap refits behind each uncertainty.")] = 200,
    seed: int = options.SEED,
    scan_topic: str | None = options.SCAN_TOPIC,
    cmd_topic: str | None = options.CMD_TOPIC,
    pose_topic: str | None = options.POSE_TOPIC,
    clock: str = options.CLOCK,
    extrinsic: options.Extrinsic | None = options.EXTRINSIC,
    base_frame: str = options.BASE_FRAME,
    localization: str = options.LOG_LOCALIZATION,
) -> None:
    """How the robot really responds to its commands (speed caps, wheel radii, track, speed gain), and what is wrong."""
    import shlex
    import sys

    from rich.console import Console

    from mplog.errors import InputError
    from mplog.extraction import ExtractOptions
    from mplog.report.degradation import DegradationConfig
    from mplog.report.logs import log_stem
    from mplog.report.run import report_logs
    from mplog.robot import Robot

    if bootstrap < 10:
        raise InputError(f"--bootstrap {bootstrap}: give at least 10 refits")
    out = output if output is not None else Path(f"{log_stem(log)}-report")
    err = Console(stderr=True, highlight=False, soft_wrap=True)
    result = report_logs(
        log,
        out,
        reference=reference,
        robot=Robot.load(robot),
        show_truth=truth,
        extract_options=ExtractOptions(
            **options.input_options(scan_topic, cmd_topic, pose_topic, clock, extrinsic, base_frame, localization)
        ),
        config=DegradationConfig(bootstrap=bootstrap),
        seed=seed,
        command="mplog " + shlex.join(sys.argv[1:]),
        on_note=lambda note: err.print(f"note: {note}"),
    )
    typer.echo(f"{result.markdown}: {result.verdict.sentence}")
