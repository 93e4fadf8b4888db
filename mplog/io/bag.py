"""Reading bags: rosbag2 (MCAP or sqlite3, a bag folder or the bare file) and ROS 1, one facade over
the storage backends (``mplog.io.storage``).

``open_bag(path)`` gives a read-only ``Bag`` that lists its topics and streams deserialized messages
one at a time, so memory stays flat however long the bag is. Which backend reads a file:

- a rosbag2 folder, a ``.db3`` file, an MCAP file of the ROS 2 profile with its summary, a ROS 1 bag of
  format 2.0 with its index: rosbags (``storage_rosbags``);
- a ROS 1 bag whose index is missing or damaged: the chunks are scanned (``storage_ros1_scan``);
- an MCAP file of the ROS 1 profile, or one rosbags cannot open (no summary, damage): the ``mcap``
  library, record by record (``storage_mcap``).

Bags that carry no message definitions are read with the ROS 2 Humble types plus ``velodyne_msgs``. What
a backend had to do to read a file is in ``Bag.notes``. Every failure to read, whatever the library
raised, becomes a one-line ``BagError`` that names the file, the byte offset where known, and what to do.
"""

from __future__ import annotations

import contextlib
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mplog.errors import BagError, MplogError
from mplog.io.storage import Storage, StorageDamage, deserialize

BAG_SUFFIXES = (".mcap", ".db3", ".bag")
MCAP_MAGIC = b"\x89MCAP0\r\n"
ROS1_MAGIC = re.compile(rb"#(ROSBAG|ROSRECORD|ROSLOG) V(\d+)\.(\d+)\n")
"""The first line of a ROS 1 bag: ``#ROSBAG V2.0`` since 2010, ``#ROSRECORD V1.2`` and ``#ROSLOG V1.x`` before."""


@dataclass(frozen=True)
class TopicInfo:
    name: str
    msgtype: str
    """ROS 2 style type name, e.g. ``sensor_msgs/msg/PointCloud2`` (ROS1 bags' types are named the same way)."""
    count: int
    readable: bool
    """Whether mplog knows the type's definition and can deserialize its messages."""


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


def _detail(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 160 else text[:157] + "..."


def _advice(kind: str) -> str:
    if kind == "ros1":
        return "`rosbag reindex` repairs an interrupted ROS 1 recording; a damaged one may only be partly readable"
    if kind == "mcap":
        return "`mcap recover in.mcap -o out.mcap` repairs an interrupted or damaged MCAP file"
    return "check that the bag was closed by its recorder (`ros2 bag reindex` rebuilds a rosbag2 folder's metadata)"


def read_failure(path: Path, kind: str, exc: BaseException, what: str = "cannot read the bag") -> BagError:
    """The one-line error for a reader's exception: the file, the offset if known, the cause, what to do."""
    at = f" at byte {exc.offset}" if isinstance(exc, StorageDamage) and exc.offset is not None else ""
    return BagError(f"{path}: {what}{at} ({_detail(exc)}); {_advice(kind)}")


def _storage_kind(file: Path) -> str:
    if file.suffix == ".bag":
        return "ros1"
    if file.suffix == ".mcap":
        return "mcap"
    if file.suffix == ".db3":
        return "sqlite3"
    return "mcap" if any(p.suffix == ".mcap" for p in file.iterdir()) else "sqlite3"


def _ros1_version(file: Path) -> tuple[int, int] | None:
    with file.open("rb") as f:
        match = ROS1_MAGIC.match(f.read(20))
    return (int(match[2]), int(match[3])) if match else None


def _open_ros1(file: Path) -> Storage:
    from mplog.io.storage_ros1_scan import Ros1ScanStorage
    from mplog.io.storage_rosbags import RosbagsStorage

    version = _ros1_version(file)
    if version is None:
        raise BagError(f"{file}: not a ROS 1 bag (it does not start with #ROSBAG V2.0); is it another kind of file?")
    if version < (2, 0):
        raise BagError(
            f"{file}: a ROS 1 bag of format {version[0]}.{version[1]} (ROS 1.0 and earlier, before 2010); mplog "
            "reads format 2.0: convert it in ROS 1 with `rosbag filter old.bag new.bag True` "
            "(rosbag reads 1.2 and writes 2.0)"
        )
    if version > (2, 0):
        raise BagError(f"{file}: a ROS 1 bag of format {version[0]}.{version[1]}, which no ROS 1 release writes")
    try:
        return RosbagsStorage(file, "ros1")
    except Exception as exc:  # rosbags asserts or raises on a damaged index; the chunks may still be whole
        reason = "the bag has no index (an interrupted recording)" if "not indexed" in str(exc) else None
        reason = reason or f"the bag's index is damaged ({_detail(exc)})"
    return Ros1ScanStorage(file, reason)


def _open_mcap(file: Path) -> Storage:
    from mplog.io.storage_mcap import McapStorage
    from mplog.io.storage_rosbags import RosbagsStorage

    with file.open("rb") as f:
        if f.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            raise BagError(f"{file}: not an MCAP file (it does not start with the MCAP magic bytes)")
    try:
        return RosbagsStorage(file, "mcap")
    except Exception as exc:  # the ROS 1 profile, a missing summary, damage: read it record by record
        detail = _detail(exc)
        reason = "" if "profile" in detail.lower() else f"the file has no readable summary section ({detail})"
        if "end magic" in detail.lower():
            reason = "the file ends before its summary section (an interrupted recording)"
    return McapStorage(file, reason)


def _open_storage(file: Path, kind: str) -> Storage:
    from mplog.io.storage_rosbags import RosbagsStorage

    if kind == "ros1":
        return _open_ros1(file)
    if kind == "mcap" and file.is_file():
        return _open_mcap(file)
    return RosbagsStorage(file, kind)


class Bag:
    """An open bag, read-only. Use through ``open_bag``."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._file = resolve_bag_path(self.path)
        self.storage = _storage_kind(self._file)
        """``mcap``, ``sqlite3`` or ``ros1``."""
        try:
            self._storage = _open_storage(self._file, self.storage)
        except MplogError:
            raise
        except PermissionError as exc:
            raise BagError(f"{self._file}: cannot open ({exc.strerror or exc}); check the file's permissions") from None
        except Exception as exc:  # the boundary: rosbags and mcap raise many kinds on damaged input
            raise read_failure(self._file, self.storage, exc) from None
        self.notes: list[str] = list(self._storage.notes)
        """What reading the file took (recovered messages, assumed formats), one sentence each."""
        store = self._storage.typestore
        self.topics: dict[str, TopicInfo] = {
            name: TopicInfo(name, c.msgtype, c.count, c.msgtype in store.fielddefs)
            for name, c in self._storage.channels.items()
        }

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics.values())

    @property
    def start_time(self) -> float:
        """Receive time of the first message, seconds (0 for an empty bag)."""
        return self._storage.start_ns * 1e-9 if self.message_count else 0.0

    @property
    def end_time(self) -> float:
        return self._storage.end_ns * 1e-9 if self.message_count else 0.0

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
        index: dict[str, int] = dict.fromkeys(topics, 0)
        for topic, stamp, raw in self.raw_messages(topics):
            yield topic, stamp, self.deserialize(topic, raw, index[topic])
            index[topic] += 1

    def deserialize(self, topic: str, raw: bytes, index: int | None = None) -> Any:
        """A raw message of ``topic`` as a message object (``index``: its place in the topic, for the error)."""
        channel = self._storage.channels[topic]
        try:
            return deserialize(self._storage.typestore, raw, channel)
        except Exception as exc:  # a damaged message: rosbags' deserializers raise several kinds
            which = f"message {index} of {topic}" if index is not None else f"a message of {topic}"
            raise BagError(
                f"{self._file}: {which} does not deserialize as {channel.msgtype} ({_detail(exc)}); "
                f"the bag is damaged there; {_advice(self.storage)}"
            ) from None

    def receive_times(self, topics: Sequence[str]) -> Iterator[tuple[str, int]]:
        """``(topic, receive time ns)`` of the messages of ``topics`` in order, without deserializing them."""
        for topic, stamp, _ in self.raw_messages([t for t in topics if t in self.topics]):
            yield topic, stamp

    def raw_messages(self, topics: Sequence[str]) -> Iterator[tuple[str, int, bytes]]:
        """``(topic, receive time ns, serialized message)`` in receive-time order; the backend's exceptions
        turned into one ``BagError``."""
        if not topics:
            return
        try:
            yield from self._storage.raw_messages(topics)
        except MplogError:
            raise
        except Exception as exc:  # the boundary, as in __init__
            raise read_failure(self._file, self.storage, exc, "cannot read the messages") from None

    def close(self) -> None:
        with contextlib.suppress(Exception):  # closing a damaged file may raise again; nothing is left to read
            self._storage.close()

    def __enter__(self) -> Bag:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_bag(path: str | Path) -> Bag:
    """Open a bag for reading (use as a context manager)."""
    return Bag(path)
