"""rosbag2 (MCAP ros2 profile, sqlite3) and indexed ROS 1 bags through rosbags' ``AnyReader``.

rosbags refuses a rosbag2 folder whose ``metadata.yaml`` leaves ``serialization_format`` empty (older
rosbag2 writers did), although every message of such a bag is CDR: its storage files are then opened
directly, which rosbags reads as CDR, and a note says so.

A ROS 1 topic may hold connections of more than one type. Where they are ROS 1's two tf types (``tf/tfMessage``
and ``tf2_msgs/TFMessage``, one layout), the topic reads as ``tf2_msgs/TFMessage``; other mixtures stay
unreadable.
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from pathlib import Path

from rosbags.highlevel import AnyReader
from ruamel.yaml import YAML

from mplog.io.messages import TF_MESSAGE, TF_TYPES
from mplog.io.storage import Channel, complete_typestore, default_typestore


def _empty_format_files(folder: Path) -> list[Path] | None:
    """The storage files of a rosbag2 folder whose metadata leaves a serialization format empty, else None."""
    try:
        doc = YAML(typ="safe").load((folder / "metadata.yaml").read_text())
        info = doc["rosbag2_bagfile_information"]
        formats = {t["topic_metadata"].get("serialization_format") or "" for t in info["topics_with_message_count"]}
        files = [folder / Path(p).name for p in info["relative_file_paths"]]
    except Exception:  # a damaged metadata.yaml: rosbags says what is wrong with it
        return None
    if "" not in formats or not files or not all(f.is_file() for f in files):
        return None
    return files


class RosbagsStorage:
    """A bag rosbags reads: a rosbag2 folder, a bare .mcap or .db3 file, or an indexed ROS 1 bag."""

    def __init__(self, path: Path, kind: str) -> None:
        self.kind = kind
        self.notes: list[str] = []
        paths = [path]
        if path.is_dir() and (files := _empty_format_files(path)) is not None:
            paths = files
            self.notes.append(
                f"{path / 'metadata.yaml'} leaves serialization_format empty (older rosbag2 writers did): "
                "read as CDR, the only format rosbag2 records"
            )
        self._reader = AnyReader(paths, default_typestore=default_typestore())
        self._reader.open()
        self.typestore = self._reader.typestore
        complete_typestore(self.typestore, {c.msgtype for c in self._reader.connections})
        encoding = "cdr" if self._reader.is2 else "ros1"
        self.channels = {
            name: Channel(name, info.msgtype or self._mixed_type(name), int(info.msgcount), encoding)
            for name, info in self._reader.topics.items()
        }
        count = sum(c.count for c in self.channels.values())
        self.start_ns = int(self._reader.start_time) if count else 0
        self.end_ns = int(self._reader.end_time) if count else 0

    def _mixed_type(self, topic: str) -> str:
        """The type a topic of several connection types reads as: tf2's where they are all tf types."""
        types = {c.msgtype for c in self._reader.connections if c.topic == topic}
        return TF_MESSAGE if types <= set(TF_TYPES) and TF_MESSAGE in self.typestore.fielddefs else "(mixed types)"

    def raw_messages(self, topics: Collection[str]) -> Iterator[tuple[str, int, bytes]]:
        wanted = set(topics)
        connections = [c for c in self._reader.connections if c.topic in wanted]
        if not connections:
            return
        for connection, stamp, raw in self._reader.messages(connections=connections):
            yield connection.topic, int(stamp), raw

    def close(self) -> None:
        self._reader.close()
