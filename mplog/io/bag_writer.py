"""Writing bags: rosbag2 MCAP (the default), rosbag2 sqlite3, or ROS 1, with rosbags.

What a path means: the output is always one file, and its suffix names the format (``.mcap``,
``.db3``, ``.bag``). For rosbag2 that file is the storage file rosbags writes inside a bag folder; it
carries its own metadata (the MCAP ``rosbag2`` metadata record, the sqlite3 ``metadata`` table), so
``AnyReader([Path("s.mcap")])`` and ``AnyReader([Path("s.db3")])`` read it directly, Foxglove opens the
MCAP, and there is no ``metadata.yaml`` beside it. The bag is written into a temporary folder next to
the target and renamed into place when complete, so a failed run leaves no half bag.

Messages use the ROS 2 Humble typestore for rosbag2 and the ROS 1 Noetic one for ROS 1 bags (plus
tf2_msgs/TFMessage, which rosbags' Noetic store lacks). Latched topics are transient-local in rosbag2
and ``latching=1`` in ROS 1. Timestamps are int64 nanoseconds.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from mplog.errors import InputError
from mplog.io.ros_messages import RosMessages

BAG_FORMATS: dict[str, str] = {"mcap": ".mcap", "db3": ".db3", "bag1": ".bag"}
"""Format names (the CLI's ``--format``) and the file suffix each must have."""

_INFINITE = QosTime(sec=2147483647, nsec=4294967295)
LATCHED_QOS = Qos(
    history=QosHistory.KEEP_LAST,
    depth=1,
    reliability=QosReliability.RELIABLE,
    durability=QosDurability.TRANSIENT_LOCAL,
    deadline=_INFINITE,
    lifespan=_INFINITE,
    liveliness=QosLiveliness.AUTOMATIC,
    liveliness_lease_duration=_INFINITE,
    avoid_ros_namespace_conventions=False,
)
"""What ROS 2 publishers of /tf_static use, so players re-publish the topic to late subscribers."""

_TFMESSAGE_ROS1 = "geometry_msgs/TransformStamped[] transforms\n"


def bag_format_for(path: str | Path, fmt: str | None = None) -> str:
    """The format of an output path: from ``fmt`` if given (it must agree with the suffix), else the suffix."""
    suffix = Path(path).suffix.lower()
    by_suffix = {s: f for f, s in BAG_FORMATS.items()}
    known = ", ".join(f"{s} ({f})" for f, s in BAG_FORMATS.items())
    if fmt is not None:
        if fmt not in BAG_FORMATS:
            raise InputError(f"unknown bag format '{fmt}': use one of {', '.join(BAG_FORMATS)}")
        if suffix != BAG_FORMATS[fmt]:
            raise InputError(
                f"output {path} does not end in {BAG_FORMATS[fmt]} as --format {fmt} needs "
                f"(readers tell the format by the suffix); name it {Path(path).with_suffix(BAG_FORMATS[fmt])}"
            )
        return fmt
    if suffix not in by_suffix:
        raise InputError(f"output {path}: cannot tell the bag format from '{suffix}'; use one of {known}")
    return by_suffix[suffix]


@dataclass
class _Topic:
    connection: Any
    msgtype: str
    count: int = 0


class BagWriter:
    """One bag being written; use as a context manager. ``messages`` builds messages for its typestore.

    >>> with BagWriter("s.mcap") as bag:
    ...     bag.add_topic("/cmd_vel", "geometry_msgs/msg/Twist")
    ...     bag.write("/cmd_vel", 1_000_000_000, bag.messages.twist(0.5, 0.0))
    """

    def __init__(self, path: str | Path, fmt: str | None = None, custom_data: dict[str, str] | None = None) -> None:
        """``custom_data``: key-value metadata for rosbag2 bags (``robot_name``, as ``ros2 bag record --custom-data``
        writes it); a ROS 1 bag has nowhere to keep it."""
        self.path = Path(path)
        self.custom_data = dict(custom_data or {})
        self.format = bag_format_for(self.path, fmt)
        self.ros1 = self.format == "bag1"
        self.typestore = get_typestore(Stores.ROS1_NOETIC if self.ros1 else Stores.ROS2_HUMBLE)
        if self.ros1:
            self.typestore.register(get_types_from_msg(_TFMESSAGE_ROS1, "tf2_msgs/msg/TFMessage"))
        self.messages = RosMessages(self.typestore, ros1=self.ros1)
        self.topics: dict[str, _Topic] = {}
        self._tmpdir: Path | None = None
        self._writer: Any = None

    def __enter__(self) -> BagWriter:
        if self.path.is_dir():
            raise InputError(f"output {self.path} is a folder; give a file name ending in {BAG_FORMATS[self.format]}")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._tmpdir = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", suffix=".part", dir=self.path.parent))
        except OSError as exc:
            raise InputError(f"cannot write the bag into {self.path.parent}: {exc.strerror}") from None
        if self.ros1:
            self._writer = Writer1(self._tmpdir / self.path.name)
        else:
            plugin = StoragePlugin.MCAP if self.format == "mcap" else StoragePlugin.SQLITE3
            self._writer = Writer2(self._tmpdir / self.path.stem, version=9, storage_plugin=plugin)
        self._writer.open()
        if not self.ros1:
            for key, value in self.custom_data.items():
                self._writer.set_custom_data(key, value)
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        assert self._tmpdir is not None
        try:
            self._writer.close()
            if exc_type is None:
                os.replace(self._storage_file(), self.path)
        finally:
            shutil.rmtree(self._tmpdir, ignore_errors=True)
            self._tmpdir = None

    def _storage_file(self) -> Path:
        assert self._tmpdir is not None
        if self.ros1:
            return self._tmpdir / self.path.name
        return self._tmpdir / self.path.stem / f"{self.path.stem}{BAG_FORMATS[self.format]}"

    def add_topic(self, topic: str, msgtype: str, latched: bool = False) -> None:
        """Declare a topic before writing to it; ``latched`` for topics published once (tf_static, truth)."""
        if topic in self.topics:
            raise ValueError(f"topic {topic} added twice")
        if self.ros1:
            conn = self._writer.add_connection(topic, msgtype, typestore=self.typestore, latching=1 if latched else 0)
        else:
            qos = [LATCHED_QOS] if latched else []
            conn = self._writer.add_connection(topic, msgtype, typestore=self.typestore, offered_qos_profiles=qos)
        self.topics[topic] = _Topic(conn, msgtype)

    def write(self, topic: str, t_ns: int, message: object) -> int:
        """Serialize and write one message at ``t_ns``; returns its size in bytes."""
        entry = self.topics[topic]
        if self.ros1:
            data = self.typestore.serialize_ros1(message, entry.msgtype)
        else:
            data = self.typestore.serialize_cdr(message, entry.msgtype)
        self._writer.write(entry.connection, int(t_ns), data)
        entry.count += 1
        return len(data)

    def write_raw(self, topic: str, t_ns: int, data: bytes) -> None:
        """Write one message already serialized for this bag's format (a copy from another bag)."""
        entry = self.topics[topic]
        self._writer.write(entry.connection, int(t_ns), data)
        entry.count += 1

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic so far."""
        return {name: t.count for name, t in self.topics.items()}
