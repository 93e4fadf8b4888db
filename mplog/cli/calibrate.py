"""``mplog calibrate``: measure a skid steer's effective track width on the healthy simulated robot."""

from __future__ import annotations

from pathlib import Path

import typer

from mplog.cli import options
from mplog.cli.app import app

OUTPUT = typer.Option(
    Path("calibration.json"), "--output", "-o", help="Calibration file to write (mplog.calibration JSON)."
)


@app.command("calibrate")
def calibrate_command(
    robot: str = options.ROBOT,
    output: Path = OUTPUT,
) -> None:
    """Drive the healthy robot in DART through turns and fit its track scale (the baseline's kinematics)."""
    from mplog.baseline.calibration import SPEEDS, TURN_RATES, calibrate_track
    from mplog.progress import task
    from mplog.robot import Robot

    bot = Robot.load(robot)
    with task("calibrating", len(SPEEDS) * len(TURN_RATES) * 2) as advance:
        calibration = calibrate_track(bot, on_progress=advance)
    calibration.save(output)
    effective = calibration.effective_track(bot)
    typer.echo(f"{calibration.describe()}: effective track {effective:.3f} m; wrote {output}")
