"""Which logs make up the fleet, which robot each belongs to, and when it was recorded.

Logs come from a manifest CSV (``path,robot,recorded_at``), from folders searched recursively (the
robot is the first folder below the one given: ``FLEET/ROBOT/...``) or from single files, and the robot
of a log found neither way is the one its own metadata names (rosbag2 ``custom_data`` ``robot_name``), else
``--robot-name``. A log's date is the manifest's, else the bag's own start
time. Every problem with the list itself (an empty fleet, a missing file, a bad date, two robots claiming
one log) is an ``InputError`` before any work starts.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from mplog.errors import InputError
from mplog.io import bag_metadata
from mplog.report.logs import BAG_SUFFIXES

MANIFEST_COLUMNS = ("path", "robot", "recorded_at")


@dataclass(frozen=True)
class FleetLog:
    """One log of the fleet."""

    path: Path
    robot: str
    recorded_at: datetime | None
    """From the manifest; None takes the bag's start time."""


def parse_time(text: str, where: str) -> datetime:
    """An ISO 8601 date or time (``2026-03-01``, ``2026-03-01T08:00:00Z``), in UTC when it names no zone."""
    try:
        value = datetime.fromisoformat(text.strip().replace("Z", "+00:00"))
    except ValueError:
        raise InputError(f"{where}: recorded_at {text!r} is not an ISO 8601 date or time (2026-03-01T08:00Z)") from None
    return value if value.tzinfo is not None else value.replace(tzinfo=timezone.utc)


def read_manifest(path: Path) -> list[FleetLog]:
    """The logs a manifest CSV names; relative paths are relative to the manifest's folder."""
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in MANIFEST_COLUMNS[:2] if c not in (reader.fieldnames or [])]
        if missing:
            raise InputError(
                f"{path}: a manifest needs the columns path,robot[,recorded_at]; missing {', '.join(missing)}"
            )
        logs = []
        for row_number, row in enumerate(reader, start=2):
            where = f"{path} row {row_number}"
            log_path = Path(row["path"] or "")
            log_path = log_path if log_path.is_absolute() else path.parent / log_path
            if not row["path"] or not log_path.exists():
                raise InputError(f"{where}: no such log {row['path']!r}")
            robot = (row["robot"] or "").strip()
            if not robot:
                raise InputError(f"{where}: the robot column is empty")
            when = row.get("recorded_at") or ""
            logs.append(FleetLog(log_path, robot, parse_time(when, where) if when.strip() else None))
    return logs


def find_bags(folder: Path) -> list[Path]:
    """Every bag below ``folder``: bag files, and rosbag2 folders taken whole (not searched inside)."""
    found = []
    for entry in sorted(folder.iterdir()):
        if entry.name.startswith("."):
            continue
        if entry.is_dir() and (entry / "metadata.yaml").is_file():
            found.append(entry)
        elif entry.is_dir():
            found.extend(find_bags(entry))
        elif entry.suffix in BAG_SUFFIXES:
            found.append(entry)
    return found


def collect_logs(paths: list[Path], robot_name: str | None = None) -> list[FleetLog]:
    """The fleet the command line names, each log once; an ``InputError`` for anything unusable."""
    logs: list[FleetLog] = []
    for given in paths:
        if not given.exists():
            raise InputError(f"{given}: no such file or folder; give bags, folders of bags or a manifest CSV")
        if given.is_file() and given.suffix == ".csv":
            logs.extend(read_manifest(given))
        elif given.is_dir() and not (given / "metadata.yaml").is_file():
            for bag in find_bags(given):
                parts = bag.relative_to(given).parts
                logs.append(FleetLog(bag, parts[0] if len(parts) > 1 else _robot_or_fail(bag, robot_name), None))
        else:
            logs.append(FleetLog(given, _robot_or_fail(given, robot_name), None))
    if not logs:
        raise InputError(f"no logs found in {', '.join(map(str, paths)) or 'nothing'}: the fleet is empty")
    return _once_each(logs)


def _robot_or_fail(bag: Path, robot_name: str | None) -> str:
    """The robot the bag's own metadata names (``custom_data`` robot_name), else ``--robot-name``."""
    named = bag_metadata.robot_name(bag)
    if named:
        return named
    if robot_name:
        return robot_name
    raise InputError(
        f"{bag}: cannot tell which robot recorded it; put it under a ROBOT/ folder, list it in a manifest CSV, "
        "record it with --custom-data robot_name=NAME or give --robot-name"
    )


def _once_each(logs: list[FleetLog]) -> list[FleetLog]:
    """Each log once; two robots claiming the same file is an error."""
    by_file: dict[Path, FleetLog] = {}
    for log in logs:
        key = log.path.resolve()
        earlier = by_file.get(key)
        if earlier is not None and earlier.robot != log.robot:
            raise InputError(f"{log.path}: claimed by two robots, {earlier.robot} and {log.robot}; a log has one robot")
        by_file.setdefault(key, log)
    return list(by_file.values())
