"""Options shared by several commands, so they read the same everywhere."""

from __future__ import annotations

import typer

ROBOT = typer.Option("jackal", "--robot", help="Robot: a built-in name (jackal) or a robot .toml file.")
WORLD = typer.Option("lab", "--world", help="World: a built-in name (lab, open) or a world .toml file.")
SEED = typer.Option(0, "--seed", help="Seed for every random draw; the same seed gives the same output.")
