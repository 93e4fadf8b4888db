"""A bag's own key-value metadata (rosbag2 ``custom_data``): where a recorder can name the robot.

``ros2 bag record --custom-data robot_name=r7`` (Iron and later) stores ``custom_data`` in the bag's metadata,
which travels with the storage file: ``metadata.yaml`` of a bag folder, the ``rosbag2`` metadata record of an
MCAP file (its ``serialized_metadata``), the ``metadata`` table of a sqlite3 file. ROS 1 bags have no such field.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path
from typing import Any

from ruamel.yaml import YAML
from ruamel.yaml.error import YAMLError

ROBOT_KEYS = ("robot_name", "robot")
"""``custom_data`` keys that name the robot, in the order they are looked for."""


def custom_data(path: str | Path) -> dict[str, str]:
    """The bag's ``custom_data`` (empty when it has none, is a ROS 1 bag or cannot be read)."""
    path = Path(path)
    try:
        if path.is_dir():
            text = (path / "metadata.yaml").read_text()
        elif path.suffix == ".mcap":
            text = _mcap_metadata(path)
        elif path.suffix == ".db3":
            text = _sqlite_metadata(path)
        else:
            return {}
        doc = YAML(typ="safe").load(text) if text else None
    except (OSError, YAMLError, sqlite3.Error, ValueError):
        return {}
    info = doc.get("rosbag2_bagfile_information", doc) if isinstance(doc, dict) else None
    data = info.get("custom_data") if isinstance(info, dict) else None
    return {str(k): str(v) for k, v in data.items()} if isinstance(data, dict) else {}


def robot_name(path: str | Path) -> str | None:
    """The robot the bag's metadata names (``ROBOT_KEYS``), or None."""
    data = custom_data(path)
    return next((data[k].strip() for k in ROBOT_KEYS if data.get(k, "").strip()), None)


def _mcap_metadata(path: Path) -> str:
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    with path.open("rb") as f:
        try:
            for record in make_reader(f).iter_metadata():
                if record.name == "rosbag2":
                    return str(record.metadata.get("serialized_metadata", ""))
        except (McapError, EOFError):  # a damaged file names no robot; reading it is extract's business
            return ""
    return ""


def _sqlite_metadata(path: Path) -> str:
    with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as db:
        try:
            row: Any = db.execute("SELECT metadata FROM metadata ORDER BY id DESC LIMIT 1").fetchone()
        except sqlite3.OperationalError:  # a bag older than the metadata table
            return ""
    return str(row[0]) if row else ""
