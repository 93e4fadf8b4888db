"""A report's LOG, from a bag or from an extract output folder, as ``LogData``.

A bag is extracted first, as ``mplog extract`` does (``mplog.extraction``: KISS-ICP or a pose topic,
and the library clustered from the primitives), into a folder of the report's output, with which bag it
came from (``source.json``); running the report again on the same, unchanged bag reuses that folder. An
extract folder holds everything a report needs (the commands as used, the joint states' wheel speeds,
a synthesized bag's truth: ``io.side_data``), so an output folder of ``mplog extract`` is read as it is,
without its bag.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mplog import __version__
from mplog.errors import BagError, InputError
from mplog.extraction import ExtractOptions, adopt_robot, extract, learn_library, write_outputs
from mplog.geometry import se3_to_se2
from mplog.io.bag import resolve_bag_path
from mplog.io.jsonfile import read_document, write_document
from mplog.io.map_files import load_map
from mplog.io.side_data import read_side_files
from mplog.io.tum import read_tum
from mplog.odometry.trajectory import pitch_of
from mplog.primitives.cluster import ClusterSettings
from mplog.primitives.library import Library
from mplog.primitives.primitive import MotionPrimitive, load_primitives
from mplog.report.inputs import LogData
from mplog.robot import Robot
from mplog.timeseries import Commands, Trajectory

SOURCE_FORMAT_VERSION = 1

LOCALIZATION_WORDS = {
    "kiss-icp": "KISS-ICP lidar odometry",
    "fused": "lidar odometry with the wheel odometry as its prior",
    "wheel-odometry": "the bag's wheel odometry",
}
"""How a report names an extraction's trajectory source (``summary.json``'s ``localization``)."""


def load_log(
    path: str | Path,
    extract_dir: str | Path,
    options: ExtractOptions | None = None,
    name: str | None = None,
    on_note: Callable[[str], None] | None = None,
    robot: Robot | None = None,
    seed: int = 0,
    commands_required: bool = True,
) -> LogData:
    """The log at ``path`` (a bag, or an extract output folder); a bag is extracted into ``extract_dir`` as
    ``mplog extract`` would (with its library, clustered with ``seed`` for ``robot``). A log without commands
    is refused unless ``commands_required`` is off (then its ``commands_kind`` says what it lacks)."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such bag or folder; give a bag (.mcap, .db3, .bag) or an extract output folder")
    if path.is_dir() and (path / "trajectory.tum").is_file():
        return read_extract_folder(path, name, commands_required=commands_required)
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise InputError(
            f"{path}: neither an extract output folder (no trajectory.tum) nor a rosbag2 folder (no metadata.yaml)"
        )
    folder = Path(extract_dir)
    if not _cached(folder, path):
        result = extract(path, options or ExtractOptions())
        if result.commands is None and commands_required:
            raise BagError(f"{path}: no velocity command topic; a report compares commands with motion (--cmd-topic)")
        adopted = adopt_robot(result, robot or Robot.load("jackal"))
        for note in result.notes:
            if on_note is not None:
                on_note(note)
        write_outputs(result, folder, learn_library(result, folder, ClusterSettings(seed=seed), adopted), adopted)
        write_document(
            folder / "source.json", "report_source", SOURCE_FORMAT_VERSION, {"fingerprint": _fingerprint(path)}
        )
    return read_extract_folder(folder, name or log_stem(path), source=str(path), commands_required=commands_required)


def read_extract_folder(
    folder: Path, name: str | None = None, source: str | None = None, commands_required: bool = True
) -> LogData:
    """A log from an extract output folder (made by ``mplog extract`` or by a report on a bag)."""
    summary = read_document(folder / "summary.json", "extract_summary", 1)
    t, transforms = read_tum(folder / "trajectory.tum")
    trajectory = Trajectory(t, se3_to_se2(transforms))
    side = read_side_files(folder)
    commands, speeds, truth = side.commands, side.wheel_speeds, side.truth
    kind = (summary.get("commands") or {}).get("kind", "sent") if commands is not None and len(commands) else "none"
    if commands_required and commands is None:
        raise InputError(
            f"{folder}: the extract folder holds no commands.csv (the bag had no command topic, or an older mplog "
            "made it): run `mplog extract` again, with --cmd-topic if needed"
        )
    if commands_required and len(commands) == 0:  # type: ignore[arg-type]
        raise InputError(f"{folder}: the log has no velocity commands; a report compares commands with motion")
    primitives: tuple[MotionPrimitive, ...] = ()
    if (folder / "primitives.json").is_file():
        primitives = tuple(load_primitives(folder / "primitives.json")[0])
    library = Library.load(folder / "library.json") if (folder / "library.json").is_file() else None
    grid = load_map(folder / "map.yaml") if (folder / "map.yaml").is_file() else None
    localization = LOCALIZATION_WORDS.get(str(summary.get("localization")), "the bag's pose topic")
    return LogData(
        name=name or log_stem(Path(str(summary.get("bag", folder.name)))),
        source=source or str(folder),
        trajectory=trajectory,
        commands=commands if commands is not None else Commands(np.zeros(0), np.zeros(0), np.zeros(0)),
        localization=localization,
        smoothing=float(summary.get("smooth_seconds") or 0.0),
        pitch=pitch_of(transforms),
        primitives=primitives,
        library=library,
        grid=grid,
        joint_states=speeds,
        truth=truth,
        commands_kind=kind,
    )


BAG_SUFFIXES = (".mcap", ".db3", ".bag")


def log_stem(path: str | Path) -> str:
    """A log's short name: the file name without its bag suffix (``a.b.mcap`` -> ``a.b``)."""
    name = Path(path).name
    for suffix in BAG_SUFFIXES:
        if name.endswith(suffix) and len(name) > len(suffix):
            return name[: -len(suffix)]
    return name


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
