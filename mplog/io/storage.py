"""What every bag storage backend gives the ``Bag`` facade: channels, raw messages, a typestore.

A backend reads one kind of file (``storage_rosbags``: rosbag2 and indexed ROS 1 bags through rosbags;
``storage_ros1_scan``: ROS 1 bags whose index is missing or damaged, read chunk by chunk;
``storage_mcap``: MCAP files rosbags cannot read, the ROS 1 profile or a file without its summary).
Backends raise whatever their libraries raise; the facade turns it into one ``BagError``. Where a
backend knows the byte offset of the damage it raises ``StorageDamage`` with it.
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from dataclasses import dataclass
from typing import Any, Protocol

from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

# velodyne_msgs as the ROS 2 velodyne driver defines them (ROS1's differ only in ``time`` for the stamp,
# which rosbags maps to the same builtin_interfaces/msg/Time).
VELODYNE_MSGS = {
    "velodyne_msgs/msg/VelodyneScan": "std_msgs/Header header\nvelodyne_msgs/VelodynePacket[] packets\n",
    "velodyne_msgs/msg/VelodynePacket": "builtin_interfaces/Time stamp\nuint8[1206] data\n",
}
IDL_SEPARATOR = "=" * 80 + "\n"


class StorageDamage(Exception):
    """A backend found the file damaged at a known byte offset."""

    def __init__(self, message: str, offset: int | None = None) -> None:
        super().__init__(message)
        self.offset = offset


@dataclass(frozen=True)
class Channel:
    """One topic as stored."""

    topic: str
    msgtype: str
    """ROS 2 style type name (``sensor_msgs/msg/PointCloud2``), whatever the bag's own spelling."""
    count: int
    encoding: str
    """``cdr`` (ROS 2) or ``ros1``."""


class Storage(Protocol):
    """A backend: an open file of one storage kind, read-only."""

    kind: str
    """``mcap``, ``sqlite3`` or ``ros1``."""
    channels: dict[str, Channel]
    typestore: Typestore
    start_ns: int
    end_ns: int
    notes: list[str]
    """What the backend had to do to read the file (recovered messages, assumed formats)."""

    def raw_messages(self, topics: Collection[str]) -> Iterator[tuple[str, int, bytes]]:
        """``(topic, receive time ns, raw bytes)`` of ``topics`` in receive-time order."""
        ...

    def close(self) -> None: ...


def default_typestore() -> Typestore:
    """ROS 2 Humble's types plus velodyne_msgs: used where a bag carries no definitions."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    types: dict[str, Any] = {}
    for name, text in VELODYNE_MSGS.items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


def typestore_from_definitions(definitions: dict[str, tuple[str, str]], used: Collection[str]) -> Typestore:
    """A typestore of the definitions a bag carries (type -> (format ``msg``/``idl``, text)), completed by
    ``default_typestore`` for the types it uses but does not define. A definition that does not parse is
    left out (its topic then reads as undefined), so one bad schema cannot make the whole bag unreadable."""
    types: dict[str, Any] = {}
    for msgtype, (fmt, text) in definitions.items():
        try:
            if fmt == "idl":
                parts = text.split(IDL_SEPARATOR)[1:] if text.startswith(f"{IDL_SEPARATOR}IDL: ") else [text]
                for part in parts:
                    types.update(get_types_from_idl(part.split("\n", 1)[1] if part.startswith("IDL: ") else part))
            elif text.strip():
                types.update(get_types_from_msg(text, msgtype))
        except Exception:  # rosbags' parsers raise several kinds on a damaged definition
            continue
    store = get_typestore(Stores.EMPTY)
    try:
        store.register(types)
    except Exception:  # conflicting damaged definitions: fall back on the known types alone
        store = get_typestore(Stores.EMPTY)
    complete_typestore(store, used)
    return store


def complete_typestore(store: Typestore, used: Collection[str]) -> None:
    """Register the default types where ``store`` lacks one of the ``used`` types (a bag may define some
    types and not others)."""
    if set(used) <= set(store.fielddefs):
        return
    fallback = default_typestore()
    known = {name: fallback.fielddefs[name] for name in fallback.fielddefs if name not in store.fielddefs}
    if set(used) & set(known):
        store.register(known)


def deserialize(store: Typestore, raw: bytes, channel: Channel) -> Any:
    if channel.encoding == "ros1":
        return store.deserialize_ros1(raw, channel.msgtype)
    return store.deserialize_cdr(raw, channel.msgtype)
