"""Reading bags: rosbag2 (MCAP or sqlite3, a bag folder or the bare file) and ROS1, through rosbags.

``open_bag(path)`` gives a read-only ``Bag`` that lists its topics and streams deserialized messages
one at a time, so memory stays flat however long the bag is. Bags that carry no message definitions
(sqlite3 bags of older ROS 2 releases) are read with the ROS 2 Humble types plus ``velodyne_msgs``,
which no rosbags type store holds. Every failure to read becomes a one-line ``BagError``.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag1 import ReaderError as Reader1Error
from rosbags.rosbag2 import ReaderError as Reader2Error
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from mplog.errors import BagError

BAG_SUFFIXES = (".mcap", ".db3", ".bag")
_READ_ERRORS = (AnyReaderError, Reader1Error, Reader2Error, SerdeError, TypesysError, EOFError)

# velodyne_msgs as the ROS 2 velodyne driver defines them (ROS1's differ only in ``time`` for the stamp,
# which rosbags maps to the same builtin_interfaces/msg/Time).
VELODYNE_MSGS = {
    "velodyne_msgs/msg/VelodyneScan": "std_msgs/Header header\nvelodyne_msgs/VelodynePacket[] packets\n",
    "velodyne_msgs/msg/VelodynePacket": "builtin_interfaces/Time stamp\nuint8[1206] data\n",
}


@dataclass(frozen=True)
class TopicInfo:
    name: str
    msgtype: str
    """ROS 2 style type name, e.g. ``sensor_msgs/msg/PointCloud2`` (ROS1 bags' types are named the same way)."""
    count: int
    readable: bool
    """Whether mplog knows the type's definition and can deserialize its messages."""


def _extra_types() -> dict[str, Any]:
    types: dict[str, Any] = {}
    for name, text in VELODYNE_MSGS.items():
        types.update(get_types_from_msg(text, name))
    return types


def default_typestore() -> Typestore:
    """ROS 2 Humble's types plus velodyne_msgs: used where a bag carries no definitions."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(_extra_types())
    return store


def resolve_bag_path(path: str | Path) -> Path:
    """The file or rosbag2 folder to open, or a ``BagError`` that says what is wrong with ``path``."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such file or folder; give a .mcap, .db3 or .bag file or a rosbag2 folder")
    if path.is_dir():
        if (path / "metadata.yaml").is_file():
            return path
        inner = [p for p in sorted(path.iterdir()) if p.suffix in (".mcap", ".db3")]
        if len(inner) == 1:
            return inner[0]
        raise BagError(f"{path}: a folder without metadata.yaml and without exactly one .mcap or .db3 file in it")
    if path.suffix not in BAG_SUFFIXES:
        raise BagError(f"{path}: not a bag (expected a .mcap, .db3 or .bag file or a rosbag2 folder)")
    if path.stat().st_size == 0:
        raise BagError(f"{path}: the file is empty")
    return path


def _read_failure(path: Path, exc: Exception) -> BagError:
    detail = " ".join(str(exc).split()) or type(exc).__name__
    hint = ""
    if path.suffix == ".mcap" or "magic" in detail.lower():
        hint = "; the file looks truncated or damaged (an interrupted recording can be repaired with `mcap recover`)"
    elif path.suffix == ".bag":
        hint = "; the file looks truncated or damaged (`rosbag reindex` can repair an interrupted recording)"
    return BagError(f"{path}: cannot read the bag ({detail}){hint}")


class Bag:
    """An open bag, read-only. Use through ``open_bag``."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._file = resolve_bag_path(self.path)
        self._reader = AnyReader([self._file], default_typestore=default_typestore())
        try:
            self._reader.open()
        except _READ_ERRORS as exc:
            raise _read_failure(self._file, exc) from None
        except OSError as exc:
            raise BagError(f"{self._file}: cannot open ({exc.strerror or exc})") from None
        self._complete_typestore()
        self.topics: dict[str, TopicInfo] = {
            name: TopicInfo(
                name=name,
                msgtype=info.msgtype or "(mixed types)",
                count=int(info.msgcount),
                readable=(info.msgtype or "") in self._reader.typestore.fielddefs,
            )
            for name, info in self._reader.topics.items()
        }

    def _complete_typestore(self) -> None:
        """Register the types a bag uses but does not define (it may define some topics and not others)."""
        store = self._reader.typestore
        fallback = default_typestore()
        missing = {c.msgtype for c in self._reader.connections} - set(store.fielddefs)
        known = {name: fallback.fielddefs[name] for name in fallback.fielddefs if name not in store.fielddefs}
        if missing & set(known):
            store.register(known)

    @property
    def storage(self) -> str:
        """``mcap``, ``sqlite3`` or ``ros1``."""
        if self._file.suffix == ".bag":
            return "ros1"
        if self._file.suffix == ".db3":
            return "sqlite3"
        if self._file.suffix == ".mcap":
            return "mcap"
        files = {p.suffix for p in self._file.iterdir()}
        return "mcap" if ".mcap" in files else "sqlite3"

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics.values())

    @property
    def start_time(self) -> float:
        """Receive time of the first message, seconds (0 for an empty bag)."""
        return self._reader.start_time * 1e-9 if self.message_count else 0.0

    @property
    def end_time(self) -> float:
        return self._reader.end_time * 1e-9 if self.message_count else 0.0

    @property
    def duration(self) -> float:
        return max(self.end_time - self.start_time, 0.0)

    def topics_of_type(self, msgtypes: Sequence[str]) -> list[TopicInfo]:
        """Topics whose type is one of ``msgtypes``, in the order of ``msgtypes``, then by name."""
        order = {t: i for i, t in enumerate(msgtypes)}
        found = [t for t in self.topics.values() if t.msgtype in order]
        return sorted(found, key=lambda t: (order[t.msgtype], t.name))

    def messages(self, topics: Sequence[str]) -> Iterator[tuple[str, int, Any]]:
        """``(topic, receive time ns, message)`` for the messages of ``topics``, in receive-time order."""
        unknown = [t for t in topics if t not in self.topics]
        if unknown:
            raise BagError(f"{self._file}: no topic {unknown[0]} in the bag")
        unreadable = [t for t in topics if not self.topics[t].readable]
        if unreadable:
            t = self.topics[unreadable[0]]
            raise BagError(f"{self._file}: topic {t.name} has type {t.msgtype}, which the bag does not define")
        connections = [c for c in self._reader.connections if c.topic in set(topics)]
        if not connections:
            return
        try:
            for connection, stamp, raw in self._reader.messages(connections=connections):
                yield connection.topic, int(stamp), self._reader.deserialize(raw, connection.msgtype)
        except _READ_ERRORS as exc:
            raise _read_failure(self._file, exc) from None

    def receive_times(self, topics: Sequence[str]) -> Iterator[tuple[str, int]]:
        """``(topic, receive time ns)`` of the messages of ``topics`` in order, without deserializing them."""
        connections = [c for c in self._reader.connections if c.topic in set(topics)]
        if not connections:
            return
        try:
            for connection, stamp, _ in self._reader.messages(connections=connections):
                yield connection.topic, int(stamp)
        except _READ_ERRORS as exc:
            raise _read_failure(self._file, exc) from None

    def close(self) -> None:
        self._reader.close()

    def __enter__(self) -> Bag:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_bag(path: str | Path) -> Bag:
    """Open a bag for reading (use as a context manager)."""
    return Bag(path)
