"""Options shared by several commands, so they read the same everywhere.

The input options (which topics, which clock, where the sensor sits) are the same for every command
that reads a bag: ``mplog extract``, ``info`` and ``report`` take them alike, and ``input_options``
turns them into the keyword arguments of ``ExtractOptions``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from mplog.sim.faults import Faults

ROBOT = typer.Option("jackal", "--robot", help="Robot: a built-in name (jackal) or a robot .toml file.")
WORLD = typer.Option("lab", "--world", help="World: a built-in name (lab, open) or a world .toml file.")
SEED = typer.Option(0, "--seed", help="Seed for every random draw; the same seed gives the same output.")
FAULT = typer.Option(
    None,
    "--fault",
    metavar="NAME=VALUE[@START[+RAMP][..END]]",
    help=(
        "A locomotion fault, repeatable: left_speed_cap, right_speed_cap (rad/s), wheel_radius_scale_fl/fr/rl/rr, "
        "payload_kg, payload_offset ('x y z' m), torque_scale, friction. Applied over --faults. With @START the "
        "fault starts at START s (left_speed_cap=5@12), +RAMP ramps it in over RAMP s (@12+3), ..END ends it."
    ),
)
SCAN_TOPIC = typer.Option(
    None, "--scan-topic", help="Lidar topic: PointCloud2, VelodyneScan or LaserScan (default: found by type and name)."
)
CMD_TOPIC = typer.Option(
    None,
    "--cmd-topic",
    help="Command topic: Twist, TwistStamped, or an Odometry whose twist stands in (default: the one that drives).",
)
POSE_TOPIC = typer.Option(
    None, "--pose-topic", help="Use this localization (Odometry, PoseStamped...) instead of lidar odometry."
)
CLOCK = typer.Option(
    "auto",
    "--clock",
    help="Message times: auto (header stamps where they are sound, else receive times, per topic), header, receive.",
)
EXTRINSIC = typer.Option(
    None, "--extrinsic", help="base_link -> sensor as x y z roll pitch yaw (m, rad); overrides /tf_static."
)
BASE_FRAME = typer.Option("base_link", "--base-frame", help="The robot's base frame in /tf_static.")
Extrinsic = tuple[float, float, float, float, float, float]


def input_options(
    scan_topic: str | None,
    cmd_topic: str | None,
    pose_topic: str | None,
    clock: str,
    extrinsic: Extrinsic | None,
    base_frame: str,
) -> dict[str, Any]:
    """The input options as keyword arguments of ``mplog.extraction.ExtractOptions``."""
    return {
        "scan_topic": scan_topic,
        "cmd_topic": cmd_topic,
        "pose_topic": pose_topic,
        "clock": clock,
        "extrinsic": extrinsic,
        "base_frame": base_frame,
    }


FAULTS_FILE = typer.Option(
    None,
    "--faults",
    help="A TOML file of faults (NAME = VALUE lines, [[schedule]] tables of name, value, start, ramp, end); "
    "--fault overrides it.",
)

FAIL_ON_MISS = typer.Option(
    False,
    "--fail-on-miss",
    help="Exit with code 1 when the run ends outside the goal tolerance or collided (for scripts and CI).",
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


def faults_from_options(faults_file: Path | None, fault: list[str] | None) -> Faults:
    """The faults that ``--faults FILE`` and the repeated ``--fault NAME=VALUE`` describe together."""
    base = Faults.load(faults_file) if faults_file is not None else None
    return Faults.parse(fault or [], base=base)
