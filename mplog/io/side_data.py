"""What a report needs from a bag besides the trajectory: the commands as read, each side's wheel speeds
from the joint states, and the simulator's truth of a synthesized bag, as files of an extract folder.

``mplog extract`` writes them (``commands.csv``, ``wheel_speeds.csv``, ``truth.json``) beside its other
outputs, so ``mplog report EXTRACT_DIR`` needs no bag. Wheel speeds are shown in a report, never
estimated from.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mplog.errors import InputError
from mplog.io.atomic import write_text
from mplog.io.bag import Bag
from mplog.io.commands_csv import read_commands_csv, write_commands_csv
from mplog.io.jsonfile import read_document
from mplog.io.messages import message_time
from mplog.timeseries import Commands, WheelSpeeds

JOINT_STATES = "/joint_states"
JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
TRUTH_TOPIC = "/mplog/truth"
COMMANDS_FILE, WHEEL_SPEEDS_FILE, TRUTH_FILE = "commands.csv", "wheel_speeds.csv", "truth.json"
SIDE_FILES = (COMMANDS_FILE, WHEEL_SPEEDS_FILE, TRUTH_FILE)


@dataclass(frozen=True)
class SideData:
    commands: Commands | None
    wheel_speeds: WheelSpeeds | None
    truth: dict[str, Any] | None


def read_joint_states_and_truth(bag: Bag, clock: str) -> tuple[WheelSpeeds | None, dict[str, Any] | None]:
    """Per-side wheel speeds of ``/joint_states`` and the ``mplog.truth`` document, in one pass over the bag."""
    joints = bag.topics.get(JOINT_STATES)
    joints = joints if joints is not None and joints.msgtype == JOINT_STATE_TYPE and joints.readable else None
    truth_topic = bag.topics.get(TRUTH_TOPIC)
    truth_topic = truth_topic if truth_topic is not None and truth_topic.readable else None
    topics = [t.name for t in (joints, truth_topic) if t is not None]
    speed_t: list[float] = []
    speeds: list[tuple[float, float]] = []
    truth = None
    for topic, receive, msg in bag.messages(topics):
        if topic == TRUTH_TOPIC:
            truth = _truth_of(msg)
        elif (side := _side_speeds(msg)) is not None:
            speed_t.append(message_time(msg, receive, clock))
            speeds.append(side)
    wheel_speeds = None
    if len(speed_t) > 1 and np.all(np.diff(speed_t) >= 0):
        keep = last_of_each_time(np.array(speed_t))
        a = np.array(speeds)[keep]
        wheel_speeds = WheelSpeeds(np.array(speed_t)[keep], a[:, 0], a[:, 1])
    return wheel_speeds, truth


def last_of_each_time(t: np.ndarray) -> np.ndarray:
    """Indices of the last sample at each distinct time of a non-decreasing ``t``: what a zero-order hold
    sees, and strictly increasing, as the CSV files and interpolation want."""
    return np.nonzero(np.append(np.diff(t) > 0, True))[0]


def _side_speeds(msg: Any) -> tuple[float, float] | None:
    """Mean speed of the joints named ``*left*`` and of those named ``*right*`` (rad/s), if it has both."""
    names = [str(n).lower() for n in msg.name]
    velocity = np.asarray(msg.velocity, dtype=float)
    if len(velocity) != len(names):
        return None
    left = [velocity[i] for i, n in enumerate(names) if "left" in n]
    right = [velocity[i] for i, n in enumerate(names) if "right" in n]
    if not left or not right:
        return None
    return float(np.mean(left)), float(np.mean(right))


def _truth_of(msg: Any) -> dict[str, Any] | None:
    try:
        doc = json.loads(msg.data)
    except (json.JSONDecodeError, TypeError):
        return None
    return doc if isinstance(doc, dict) and doc.get("format") == "mplog.truth" else None


def write_side_files(folder: Path, side: SideData) -> None:
    """The side data as files of ``folder``; a file whose data is absent is not written."""
    if side.commands is not None:
        c = side.commands
        keep = last_of_each_time(c.t)
        write_commands_csv(folder / COMMANDS_FILE, Commands(c.t[keep], c.v[keep], c.w[keep]))
    if side.wheel_speeds is not None:
        s = side.wheel_speeds
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(("t", "left", "right"))
        writer.writerows((f"{t:.9f}", f"{a:.6f}", f"{b:.6f}") for t, a, b in zip(s.t, s.left, s.right, strict=True))
        write_text(folder / WHEEL_SPEEDS_FILE, out.getvalue())
    if side.truth is not None:
        write_text(folder / TRUTH_FILE, json.dumps(side.truth, indent=1) + "\n")


def read_side_files(folder: Path) -> SideData:
    """The side data of an extract folder (None for what it lacks)."""
    commands = read_commands_csv(folder / COMMANDS_FILE) if (folder / COMMANDS_FILE).is_file() else None
    truth = read_document(folder / TRUTH_FILE, "truth", 1) if (folder / TRUTH_FILE).is_file() else None
    return SideData(commands, _read_wheel_speeds(folder / WHEEL_SPEEDS_FILE), truth)


def _read_wheel_speeds(path: Path) -> WheelSpeeds | None:
    if not path.is_file():
        return None
    rows = list(csv.reader(path.read_text().splitlines()))
    try:
        a = np.array([[float(v) for v in row] for row in rows[1:] if row], dtype=float).reshape(-1, 3)
    except ValueError:
        raise InputError(f"{path}: not a t,left,right CSV of wheel speeds") from None
    return WheelSpeeds(a[:, 0], a[:, 1], a[:, 2]) if len(a) > 1 else None
