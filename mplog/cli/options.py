"""Options shared by several commands, so they read the same everywhere.

The input options (which topics, which clock, where the sensor sits) are the same for every command
that reads a bag: ``mplog extract``, ``info`` and ``report`` take them alike, and ``input_options``
turns them into the keyword arguments of ``ExtractOptions``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from mplog.defaults import (
    DEFAULT_STOP_TOLERANCE,
    DEFAULT_XY,
    DEFAULT_XY_TOLERANCE,
    DEFAULT_YAW,
    EXTRACT_LOCALIZATIONS,
    LOCALIZATIONS,
)
from mplog.errors import InputError

if TYPE_CHECKING:
    from mplog.sim.faults import Faults

ROBOT = typer.Option(
    None,
    "--robot",
    help="Robot: a built-in name (jackal, husky, neato, turtlebot3_burger, turtlebot3_waffle), a robot .toml file, "
    "or DRIVE:KEY=VALUE,... (differential:wheel_radius=0.035,track_width=0.25,max_linear_speed=0.3,length=0.33,"
    "width=0.32); default: a Jackal, noted as assumed.",
)
WORLD = typer.Option(
    "lab",
    "--world",
    help="World: a built-in name (lab, open), a world .toml file, or a map MAP.yaml (its occupied cells as obstacles).",
)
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
    None, "--extrinsic", help="base_link -> sensor as x y z roll pitch yaw (m, rad); overrides /tf_static and /tf."
)
BASE_FRAME = typer.Option("base_link", "--base-frame", help="The robot's base frame in /tf_static and /tf.")
LOG_LOCALIZATION = typer.Option(
    "auto",
    "--localization",
    metavar="|".join(EXTRACT_LOCALIZATIONS),
    help="Where the trajectory comes from: kiss-icp (the lidar alone), wheel-odometry (the bag's nav_msgs/Odometry), "
    "fused (the lidar with the wheel odometry as its motion prior), auto (fused for a 2D lidar with odometry, else "
    "the lidar alone, else the odometry).",
)
Extrinsic = tuple[float, float, float, float, float, float]


def input_options(
    scan_topic: str | None,
    cmd_topic: str | None,
    pose_topic: str | None,
    clock: str,
    extrinsic: Extrinsic | None,
    base_frame: str,
    localization: str = "auto",
) -> dict[str, Any]:
    """The input options as keyword arguments of ``mplog.extraction.ExtractOptions``."""
    if localization not in EXTRACT_LOCALIZATIONS:
        raise InputError(f"--localization must be one of {', '.join(EXTRACT_LOCALIZATIONS)}, got '{localization}'")
    return {
        "scan_topic": scan_topic,
        "cmd_topic": cmd_topic,
        "pose_topic": pose_topic,
        "clock": clock,
        "extrinsic": extrinsic,
        "base_frame": base_frame,
        "localization": localization,
    }


FAULTS_FILE = typer.Option(
    None,
    "--faults",
    help="A TOML file of faults (NAME = VALUE lines, \\[\\[schedule]] tables of name, value, start, ramp, end); "
    "--fault overrides it.",
)

FAIL_ON_MISS = typer.Option(
    False,
    "--fail-on-miss",
    help="Exit with code 1 when the run ends outside the goal tolerance or collided (for scripts and CI).",
)
STOP_TOLERANCE = typer.Option(
    DEFAULT_STOP_TOLERANCE,
    "--stop-tolerance",
    help="Every navigator stops when its own localization puts it this close to the goal (m); success is judged on "
    "the true pose against --xy-tolerance.",
)
XY_TOLERANCE = typer.Option(
    DEFAULT_XY_TOLERANCE,
    "--xy-tolerance",
    help="Success: the true end pose within this distance of the goal (m), and no collision.",
)


def faults_from_options(faults_file: Path | None, fault: list[str] | None) -> Faults:
    """The faults that ``--faults FILE`` and the repeated ``--fault NAME=VALUE`` describe together."""
    from mplog.sim.faults import Faults

    base = Faults.load(faults_file) if faults_file is not None else None
    return Faults.parse(fault or [], base=base)


GOAL = typer.Option(
    ...,
    "--goal",
    metavar="X Y [YAW]",
    help="Goal X Y in metres; plan also takes a heading YAW in radians as a third value (--goal 3 2 1.57).",
)
GOAL_YAW = typer.Option(None, "--goal-yaw", help="Goal heading in radians (the same as a third --goal value).")
SCHEDULER = typer.Option(
    None,
    "--scheduler",
    metavar="tcp://HOST:PORT",
    help="Run the tasks on this running Dask scheduler's workers instead of on this machine.",
)
BENCH_OUTPUT = typer.Option(
    None,
    "--output",
    help="Also write the figures as versioned JSON (mplog.bench_<command>), with the machine, its load at the start "
    "and end, the date, mplog's version and commit, and the command line.",
)
JOBS = typer.Option(1, "--jobs", "-j", help="Runs in parallel (processes); the results do not depend on it.")
TIME_LIMIT = typer.Option(20.0, "--time-limit", help="Simulated seconds each run is given before it is stopped.")
MCAP = typer.Option(
    None,
    "--mcap",
    help="Also write a rosbag2 MCAP here that Foxglove opens (a driven run's: commands, poses, wheels; mplog extract "
    "reads it).",
)
RESOLUTION = typer.Option(
    0.05,
    "--resolution",
    help="Grid cell size in metres: of the map (extract), of a --world's ground truth (plan), of the lattice "
    "(library export: your costmap's).",
)
LOCALIZATION = typer.Option(
    None,
    "--localization",
    metavar="|".join(LOCALIZATIONS),
    help="Where every navigator's pose comes from: ground-truth (the simulator's), wheel-odometry (the encoders) or "
    "kiss-icp (KISS-ICP on the simulated VLP-16). Default: navigate and bench give mp ground truth and the "
    "baselines wheel odometry (their stacks' default); experiments give every method ground truth.",
)


def arms_option(default: Sequence[str]) -> Any:
    """``--arms`` of the experiments (one list, one vocabulary: the names of ``mplog.experiments.arms.ARMS``)."""
    from mplog.defaults import ARM_NAMES

    return typer.Option(",".join(default), "--arms", help=f"Comma-separated arms: {', '.join(ARM_NAMES)}.")


CONSISTENCY_XY = typer.Option(DEFAULT_XY, "--consistency-xy", help="CCDMP/CCCMP position threshold (m), measured.")
CONSISTENCY_YAW = typer.Option(DEFAULT_YAW, "--consistency-yaw", help="CCDMP/CCCMP heading threshold (rad), measured.")


def localization_for(localization: str | None, default: str) -> str:
    """The ``--localization`` name, or ``default`` where none was given; a one-line error for an unknown one."""
    name = default if localization is None else localization
    if name not in LOCALIZATIONS:
        raise InputError(f"--localization must be one of {', '.join(LOCALIZATIONS)}, got '{name}'")
    return name


def goal_from_options(goal: tuple[float, float], extra_args: list[str], goal_yaw: float | None) -> list[float]:
    """X Y and, where one was given (a third --goal value or --goal-yaw, not both), the heading.

    Click has no option of two or three values, so a heading arrives as a leftover argument of a command that
    allows extra arguments."""
    xy_yaw = list(goal)
    if extra_args and goal_yaw is not None:
        raise InputError("give the goal heading once: as a third --goal value or as --goal-yaw")
    if extra_args:
        extras = " ".join(extra_args)
        try:
            (extra,) = (float(a) for a in extra_args)
        except ValueError:
            if any(a.startswith("--") for a in extra_args):
                raise InputError(f"no such option in '{extras}'; see --help") from None
            raise InputError(f"unexpected arguments '{extras}': --goal takes X Y and an optional YAW") from None
        xy_yaw.append(extra)
    elif goal_yaw is not None:
        xy_yaw.append(goal_yaw)
    return xy_yaw


GOAL_ARGS = {"allow_extra_args": True, "ignore_unknown_options": True, "help_option_names": ["-h", "--help"]}
"""Context settings of a command that takes ``GOAL``: a goal heading arrives as an extra argument."""
