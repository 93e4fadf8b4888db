"""Options shared by several commands, so they read the same everywhere."""

from __future__ import annotations

from pathlib import Path

import typer

from mplog.sim.faults import Faults

ROBOT = typer.Option("jackal", "--robot", help="Robot: a built-in name (jackal) or a robot .toml file.")
WORLD = typer.Option("lab", "--world", help="World: a built-in name (lab, open) or a world .toml file.")
SEED = typer.Option(0, "--seed", help="Seed for every random draw; the same seed gives the same output.")
FAULT = typer.Option(
    None,
    "--fault",
    metavar="NAME=VALUE",
    help=(
        "A locomotion fault, repeatable: left_speed_cap, right_speed_cap (rad/s), wheel_radius_scale_fl/fr/rl/rr, "
        "payload_kg, payload_offset ('x y z' m), torque_scale, friction. Applied over --faults."
    ),
)
STOP_TOLERANCE = typer.Option(
    0.15,
    "--stop-tolerance",
    help="Every navigator stops when its own localization puts it this close to the goal (m); success is judged on "
    "the true pose against --xy-tolerance.",
)
XY_TOLERANCE = typer.Option(
    0.25, "--xy-tolerance", help="Success: the true end pose within this distance of the goal (m), and no collision."
)
FAULTS_FILE = typer.Option(None, "--faults", help="A TOML file of faults (NAME = VALUE lines); --fault overrides it.")


def faults_from_options(faults_file: Path | None, fault: list[str] | None) -> Faults:
    """The faults that ``--faults FILE`` and the repeated ``--fault NAME=VALUE`` describe together."""
    base = Faults.load(faults_file) if faults_file is not None else None
    return Faults.parse(fault or [], base=base)
