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
FAULTS_FILE = typer.Option(None, "--faults", help="A TOML file of faults (NAME = VALUE lines); --fault overrides it.")

FAIL_ON_MISS = typer.Option(
    False,
    "--fail-on-miss",
    help="Exit with code 1 when the run ends outside the goal tolerance or collided (for scripts and CI).",
)


def faults_from_options(faults_file: Path | None, fault: list[str] | None) -> Faults:
    """The faults that ``--faults FILE`` and the repeated ``--fault NAME=VALUE`` describe together."""
    base = Faults.load(faults_file) if faults_file is not None else None
    return Faults.parse(fault or [], base=base)
