"""The fleet folder: one result folder per log, keyed by the log's content and the settings.

``FLEET_DIR/logs/<content>-<settings>/`` holds one log's extraction and estimates; a folder exists only
once complete (it is written under a hidden staging name and renamed in one step), so a re-run skips
exactly the logs whose content and settings it has already seen, and a run killed half way leaves only
hidden staging folders, removed by the next run. ``index.json`` says which robot each log belongs to
and when it was recorded; ``extract.json`` is the last run's summary.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from mplog import __version__
from mplog.errors import InputError
from mplog.io.bag import resolve_bag_path
from mplog.io.jsonfile import read_document, write_document

LOGS = "logs"
INDEX = "index.json"
DONE = "fleet_log.json"
"""Written last inside a log's folder, before the folder is renamed into place."""
INDEX_FORMAT_VERSION = 1
STAGING_PREFIX = ".staging-"


@dataclass(frozen=True)
class FleetSettings:
    """Everything that changes a log's result: part of its key."""

    robot_description: str = "jackal"
    cmd_topic: str | None = None
    pose_topic: str | None = None
    bootstrap: int = 200
    seed: int = 0
    localization: str = "auto"

    def key(self) -> str:
        text = json.dumps({**asdict(self), "mplog": __version__}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:8]


def content_hash(bag: Path) -> str:
    """SHA-256 of the bag's bytes (every file of a rosbag2 folder, by name): the same log anywhere, any name."""
    path = resolve_bag_path(bag)
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    digest = hashlib.sha256()
    for file in files:
        if path.is_dir():
            digest.update(str(file.relative_to(path)).encode())
        with file.open("rb") as f:
            while chunk := f.read(1 << 20):
                digest.update(chunk)
    return digest.hexdigest()


def log_folder(fleet_dir: Path, content: str, settings: FleetSettings) -> Path:
    return fleet_dir / LOGS / f"{content[:16]}-{settings.key()}"


def is_done(folder: Path) -> bool:
    return (folder / DONE).is_file()


def remove_stale_staging(fleet_dir: Path) -> int:
    """Remove staging folders a killed run left behind; how many."""
    logs = fleet_dir / LOGS
    stale = list(logs.glob(STAGING_PREFIX + "*")) if logs.is_dir() else []
    for folder in stale:
        shutil.rmtree(folder, ignore_errors=True)
    return len(stale)


def read_index(fleet_dir: Path) -> dict[str, dict[str, Any]]:
    """Every log the fleet folder knows: folder name -> robot, recorded_at, source path, content hash."""
    path = fleet_dir / INDEX
    if not path.is_file():
        return {}
    return dict(read_document(path, "fleet_index", INDEX_FORMAT_VERSION)["logs"])


def write_index(fleet_dir: Path, entries: dict[str, dict[str, Any]]) -> Path:
    return write_document(
        fleet_dir / INDEX, "fleet_index", INDEX_FORMAT_VERSION, {"logs": dict(sorted(entries.items()))}
    )


def fleet_folder(path: Path) -> Path:
    """A fleet folder made by ``mplog fleet extract``, or an InputError."""
    if not (path / INDEX).is_file():
        raise InputError(
            f"{path}: not a fleet folder (no {INDEX}); make one with mplog fleet extract LOGS --output {path}"
        )
    return path
