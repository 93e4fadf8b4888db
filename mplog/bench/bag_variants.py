"""The same log in every storage a ROS user meets, rewritten from a bag mplog wrote: the sources ``mplog bench fuzz``
damages (so the bench needs them at run time), which the reading tests read as well.

From a ROS 1 bag: bz2 and lz4 chunks, no index (an interrupted recording),
and MCAP of the ROS 1 profile (what converting a ROS 1 bag to MCAP gives). From a rosbag2 MCAP file:
zstd and lz4 chunks, and no summary (a recording that was cut before its end). From a rosbag2 sqlite3
file: a bag folder whose metadata leaves ``serialization_format`` empty, as older rosbag2 writers did.
Messages are copied as raw bytes, never re-serialized, so every variant holds exactly the same data.
"""

from __future__ import annotations

import shutil
import sqlite3
import struct
from collections.abc import Callable
from pathlib import Path

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from rosbags.interfaces import ConnectionExtRosbag1
from rosbags.rosbag1 import Reader as Reader1
from rosbags.rosbag1 import Writer as Writer1
from rosbags.typesys.msg import denormalize_msgtype
from ruamel.yaml import YAML


def ros1_compressed(source: Path, target: Path, compression: str) -> Path:
    """A copy of a ROS 1 bag with its chunks compressed (``bz2`` or ``lz4``)."""
    target.unlink(missing_ok=True)
    writer = Writer1(target)
    writer.set_compression(getattr(Writer1.CompressionFormat, compression.upper()))
    with Reader1(source) as reader, writer:
        conns = {}
        for c in reader.connections:
            assert isinstance(c.ext, ConnectionExtRosbag1)  # a ROS1 reader's connections carry ROS1 fields
            conns[c.id] = writer.add_connection(
                c.topic,
                c.msgtype,
                msgdef=c.msgdef.data,
                md5sum=c.digest,
                callerid=c.ext.callerid,
                latching=c.ext.latching,
            )
        for c, t, raw in reader.messages():
            writer.write(conns[c.id], t, raw)
    return target


def ros1_unindexed(source: Path, target: Path) -> Path:
    """A ROS 1 bag as an interrupted recording leaves it: no index section, ``index_pos`` 0."""
    data = bytearray(source.read_bytes())
    index_pos = _ros1_header_u64(data, b"index_pos")
    del data[index_pos:]
    _ros1_set_header_u64(data, b"index_pos", 0)
    target.write_bytes(bytes(data))
    return target


def _ros1_field(data: bytes | bytearray, name: bytes) -> int:
    """Offset of the value of field ``name`` in the bag header record (right after the magic line)."""
    at = data.find(name + b"=", 13, 13 + 4096)
    if at < 0:
        raise ValueError(f"no {name!r} in the bag header")
    return at + len(name) + 1


def _ros1_header_u64(data: bytes | bytearray, name: bytes) -> int:
    return struct.unpack_from("<Q", data, _ros1_field(data, name))[0]


def _ros1_set_header_u64(data: bytearray, name: bytes, value: int) -> None:
    struct.pack_into("<Q", data, _ros1_field(data, name), value)


def mcap_ros1_profile(source: Path, target: Path, compression: str = "zstd") -> Path:
    """An MCAP file of the ROS 1 profile from a ROS 1 bag, as ``mcap convert`` writes one."""
    with Reader1(source) as reader, target.open("wb") as f:
        writer = Writer(f, compression=CompressionType[compression.upper()])
        writer.start(profile="ros1", library="mplog bag_variants")
        schemas: dict[str, int] = {}
        channels: dict[int, int] = {}
        for c in reader.connections:
            name = denormalize_msgtype(c.msgtype)
            if name not in schemas:
                schemas[name] = writer.register_schema(name, "ros1msg", c.msgdef.data.encode())
            channels[c.id] = writer.register_channel(c.topic, "ros1", schemas[name], {"md5sum": c.digest})
        for c, t, raw in reader.messages():
            writer.add_message(channels[c.id], log_time=t, data=raw, publish_time=t)
        writer.finish()
    return target


def mcap_recompressed(source: Path, target: Path, compression: str) -> Path:
    """A copy of a rosbag2 MCAP file with its chunks compressed by ``zstd``, ``lz4`` or ``none``."""
    with source.open("rb") as src, target.open("wb") as f:
        reader = make_reader(src)
        header = reader.get_header()
        writer = Writer(f, compression=CompressionType[compression.upper()])
        writer.start(profile=header.profile, library=header.library)
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if schema is not None and schema.id not in schema_ids:
                schema_ids[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channel_ids:
                sid = schema_ids[schema.id] if schema is not None else 0
                channel_ids[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, sid, dict(channel.metadata)
                )
            writer.add_message(
                channel_ids[channel.id], message.log_time, message.data, message.publish_time, message.sequence
            )
        src.seek(0)
        for metadata in make_reader(src).iter_metadata():
            writer.add_metadata(metadata.name, dict(metadata.metadata))
        writer.finish()
    return target


def mcap_without_summary(source: Path, target: Path) -> Path:
    """An MCAP file cut where its data section ends (a recorder killed before writing the summary)."""
    data = source.read_bytes()
    with source.open("rb") as f:
        summary = make_reader(f).get_summary()
    # DataEnd is opcode 0x0F with a 4-byte CRC: find the last one, keep everything before it.
    cut = data.rfind(b"\x0f\x04\x00\x00\x00\x00\x00\x00\x00")
    if summary is None or cut < 0:
        raise ValueError(f"{source}: no summary to leave out")
    target.write_bytes(data[:cut])
    return target


def sqlite3_empty_format(source: Path, target: Path) -> Path:
    """A rosbag2 sqlite3 bag folder whose metadata and topics table leave ``serialization_format`` empty."""
    from mplog.io.bag import open_bag

    target.mkdir(parents=True, exist_ok=True)
    db3 = target / f"{target.name}_0.db3"
    shutil.copyfile(source, db3)
    with sqlite3.connect(db3) as db:
        db.execute("UPDATE topics SET serialization_format = ''")
    db.close()
    with open_bag(db3) as bag:
        topics, count = bag.topics, bag.message_count
        start, end = round(bag.start_time * 1e9), round(bag.end_time * 1e9)
    info = {
        "version": 5,
        "storage_identifier": "sqlite3",
        "duration": {"nanoseconds": end - start},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.msgtype,
                    "serialization_format": "",
                    "offered_qos_profiles": "",
                },
                "message_count": t.count,
            }
            for t in topics.values()
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [db3.name],
    }
    with (target / "metadata.yaml").open("w") as f:
        YAML().dump({"rosbag2_bagfile_information": info}, f)
    return target


VARIANTS: dict[str, tuple[str, Callable[[Path, Path], Path], str]] = {
    # name: (source storage, make, file name)
    "ros1 bz2": ("ros1", lambda s, t: ros1_compressed(s, t, "bz2"), "bz2.bag"),
    "ros1 lz4": ("ros1", lambda s, t: ros1_compressed(s, t, "lz4"), "lz4.bag"),
    "ros1 no index": ("ros1", ros1_unindexed, "unindexed.bag"),
    "mcap ros1 profile": ("ros1", mcap_ros1_profile, "ros1profile.mcap"),
    "mcap zstd": ("mcap", lambda s, t: mcap_recompressed(s, t, "zstd"), "zstd.mcap"),
    "mcap lz4": ("mcap", lambda s, t: mcap_recompressed(s, t, "lz4"), "lz4.mcap"),
    "mcap no summary": ("mcap", mcap_without_summary, "nosummary.mcap"),
    "sqlite3 empty format": ("sqlite3", sqlite3_empty_format, "emptyformat"),
}
"""Every variant: which storage it is made from, how, and its file (or folder) name."""
