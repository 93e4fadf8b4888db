"""A report's LOG, from a bag or from an extract output folder, as ``LogData``.

A bag is extracted first, as ``mplog extract`` does (``mplog.extraction``: KISS-ICP or a pose topic,
and the library clustered from the primitives), into a folder of the report's output. Beside the
extract's files go what it does not keep and a report needs: the commands (``commands.csv``), each
side's wheel speeds from the joint states (``wheel_speeds.csv``, shown but never estimated from), the
simulator's truth of a synthesized bag (``truth.json``) and which bag it all came from
(``source.json``). Running the report again on the same, unchanged bag reuses that folder. An extract
output folder made by ``mplog extract`` is read as it is; its commands, joint states and truth come
from the bag its ``summary.json`` names.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mplog import __version__
from mplog.errors import BagError, InputError
from mplog.extraction import ExtractOptions, extract, learn_library, write_outputs
from mplog.geometry import se3_to_se2
from mplog.io.atomic import write_text
from mplog.io.bag import Bag, open_bag, resolve_bag_path
from mplog.io.commands_csv import read_commands_csv, write_commands_csv
from mplog.io.jsonfile import read_document, write_document
from mplog.io.map_files import load_map
from mplog.io.messages import command_of, message_time
from mplog.io.topics import choose_command_topic
from mplog.io.tum import read_tum
from mplog.odometry.trajectory import pitch_of
from mplog.primitives.cluster import ClusterSettings
from mplog.primitives.library import Library
from mplog.primitives.primitive import load_primitives
from mplog.report.inputs import LogData, WheelSpeeds
from mplog.robot import Robot
from mplog.timeseries import Commands, Trajectory

JOINT_STATES = "/joint_states"
JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
TRUTH_TOPIC = "/mplog/truth"
SOURCE_FORMAT_VERSION = 1


@dataclass(frozen=True)
class SideData:
    """What a report needs from a bag besides the extract: commands, joint states, truth."""

    commands: Commands | None
    wheel_speeds: WheelSpeeds | None
    truth: dict[str, Any] | None


def load_log(
    path: str | Path,
    extract_dir: str | Path,
    options: ExtractOptions | None = None,
    name: str | None = None,
    on_note: Callable[[str], None] | None = None,
    robot: Robot | None = None,
    seed: int = 0,
) -> LogData:
    """The log at ``path`` (a bag, or an extract output folder); a bag is extracted into ``extract_dir`` as
    ``mplog extract`` would (with its library, clustered with ``seed`` for ``robot``)."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such bag or folder; give a bag (.mcap, .db3, .bag) or an extract output folder")
    if path.is_dir() and (path / "trajectory.tum").is_file():
        return read_extract_folder(path, name)
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise InputError(
            f"{path}: neither an extract output folder (no trajectory.tum) nor a rosbag2 folder (no metadata.yaml)"
        )
    folder = Path(extract_dir)
    if not _cached(folder, path):
        result = extract(path, options or ExtractOptions())
        for note in result.notes:
            if on_note is not None:
                on_note(note)
        if result.commands is None:
            raise BagError(f"{path}: no velocity command topic; a report compares commands with motion (--cmd-topic)")
        write_outputs(result, folder, learn_library(result, folder, ClusterSettings(seed=seed), robot))
        with open_bag(path) as bag:
            side = _read_side_data(bag, None, "header")
        _write_side_files(folder, path, result.commands, side)
    return read_extract_folder(folder, name or log_stem(path), source=str(path))


def read_extract_folder(folder: Path, name: str | None = None, source: str | None = None) -> LogData:
    """A log from an extract output folder (and, for what it lacks, from the bag its summary names)."""
    summary = read_document(folder / "summary.json", "extract_summary", 1)
    t, transforms = read_tum(folder / "trajectory.tum")
    trajectory = Trajectory(t, se3_to_se2(transforms))
    if (folder / "commands.csv").is_file():
        commands: Commands | None = read_commands_csv(folder / "commands.csv")
        speeds = _read_wheel_speeds(folder / "wheel_speeds.csv")
        truth = read_document(folder / "truth.json", "truth", 1) if (folder / "truth.json").is_file() else None
    else:
        bag_path = Path(str(summary.get("bag", "")))
        if not bag_path.exists():
            raise InputError(
                f"{folder}: the extract output holds no commands and its bag {bag_path} is not there; "
                "give the bag itself as LOG"
            )
        topic = (summary.get("topics") or {}).get("commands") or {}
        with open_bag(bag_path) as bag:
            side = _read_side_data(bag, topic.get("name"), str(summary.get("clock", "header")))
        commands, speeds, truth = side.commands, side.wheel_speeds, side.truth
    if commands is None or len(commands) == 0:
        raise InputError(f"{folder}: the log has no velocity commands; a report compares commands with motion")
    primitives = ()
    if (folder / "primitives.json").is_file():
        primitives = tuple(load_primitives(folder / "primitives.json")[0])
    library = Library.load(folder / "library.json") if (folder / "library.json").is_file() else None
    grid = load_map(folder / "map.yaml") if (folder / "map.yaml").is_file() else None
    localization = "KISS-ICP lidar odometry" if summary.get("localization") == "kiss-icp" else "the bag's pose topic"
    return LogData(
        name=name or log_stem(Path(str(summary.get("bag", folder.name)))),
        source=source or str(folder),
        trajectory=trajectory,
        commands=commands,
        localization=localization,
        smoothing=float(summary.get("smooth_seconds") or 0.0),
        pitch=pitch_of(transforms),
        primitives=primitives,
        library=library,
        grid=grid,
        joint_states=speeds,
        truth=truth,
    )


BAG_SUFFIXES = (".mcap", ".db3", ".bag")


def log_stem(path: str | Path) -> str:
    """A log's short name: the file name without its bag suffix (``a.b.mcap`` -> ``a.b``)."""
    name = Path(path).name
    for suffix in BAG_SUFFIXES:
        if name.endswith(suffix) and len(name) > len(suffix):
            return name[: -len(suffix)]
    return name


# --- the side data -----------------------------------------------------------------------------


def _read_side_data(bag: Bag, command_topic: str | None, clock: str) -> SideData:
    """Commands, per-side joint-state wheel speeds and the truth document, in one pass over the bag."""
    choice = choose_command_topic(bag, command_topic)
    command = choice.topic if choice is not None else None
    joints = bag.topics.get(JOINT_STATES)
    joints = joints if joints is not None and joints.msgtype == JOINT_STATE_TYPE and joints.readable else None
    truth_topic = bag.topics.get(TRUTH_TOPIC)
    topics = [*([command.name] if command else []), *([joints.name] if joints else [])]
    topics += [TRUTH_TOPIC] if truth_topic else []
    cmd_t: list[float] = []
    cmd_vw: list[tuple[float, float]] = []
    speed_t: list[float] = []
    speeds: list[tuple[float, float]] = []
    truth = None
    for topic, receive, msg in bag.messages(topics):
        if joints is not None and topic == joints.name:
            side = _side_speeds(msg)
            if side is not None:
                speed_t.append(message_time(msg, receive, clock))
                speeds.append(side)
        elif topic == TRUTH_TOPIC:
            truth = _truth_of(msg)
        elif command is not None:
            cmd_t.append(message_time(msg, receive, clock))
            cmd_vw.append(command_of(msg, command.msgtype))
    wheel_speeds = None
    if len(speed_t) > 1 and np.all(np.diff(speed_t) >= 0):
        keep = _last_of_each_time(np.array(speed_t))
        a = np.array(speeds)[keep]
        wheel_speeds = WheelSpeeds(np.array(speed_t)[keep], a[:, 0], a[:, 1])
    commands = None
    if command is not None:
        vw = np.asarray(cmd_vw, dtype=float).reshape(-1, 2)
        try:
            commands = Commands(np.asarray(cmd_t), vw[:, 0], vw[:, 1])
        except InputError as exc:
            raise BagError(f"{bag.path}: {command.name}: {exc}") from None
    return SideData(commands, wheel_speeds, truth)


def _last_of_each_time(t: np.ndarray) -> np.ndarray:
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


# --- the cache ---------------------------------------------------------------------------------


def _fingerprint(bag_path: Path) -> dict[str, Any]:
    file = resolve_bag_path(bag_path)
    stat = file.stat()
    return {"bag": str(file.resolve()), "size": stat.st_size, "mtime_ns": stat.st_mtime_ns, "mplog": __version__}


def _cached(folder: Path, bag_path: Path) -> bool:
    """Whether ``folder`` holds this run's extraction of this very bag."""
    if not (folder / "source.json").is_file() or not (folder / "commands.csv").is_file():
        return False
    try:
        doc = read_document(folder / "source.json", "report_source", SOURCE_FORMAT_VERSION)
    except InputError:
        return False
    return doc.get("fingerprint") == _fingerprint(bag_path)


def _write_side_files(folder: Path, bag_path: Path, commands: Commands, side: SideData) -> None:
    keep = _last_of_each_time(commands.t)
    write_commands_csv(folder / "commands.csv", Commands(commands.t[keep], commands.v[keep], commands.w[keep]))
    if side.wheel_speeds is not None:
        s = side.wheel_speeds
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(("t", "left", "right"))
        writer.writerows((f"{t:.9f}", f"{a:.6f}", f"{b:.6f}") for t, a, b in zip(s.t, s.left, s.right, strict=True))
        write_text(folder / "wheel_speeds.csv", out.getvalue())
    else:
        (folder / "wheel_speeds.csv").unlink(missing_ok=True)
    if side.truth is not None:
        write_text(folder / "truth.json", json.dumps(side.truth, indent=1) + "\n")
    else:
        (folder / "truth.json").unlink(missing_ok=True)
    write_document(
        folder / "source.json", "report_source", SOURCE_FORMAT_VERSION, {"fingerprint": _fingerprint(bag_path)}
    )


def _read_wheel_speeds(path: Path) -> WheelSpeeds | None:
    if not path.is_file():
        return None
    rows = list(csv.reader(path.read_text().splitlines()))
    try:
        a = np.array([[float(v) for v in row] for row in rows[1:] if row], dtype=float).reshape(-1, 3)
    except ValueError:
        raise InputError(f"{path}: not a t,left,right CSV of wheel speeds") from None
    return WheelSpeeds(a[:, 0], a[:, 1], a[:, 2]) if len(a) > 1 else None
