"""ROS 1 bags (format 2.0) whose index is missing or damaged, read by scanning the chunks as
``rosbag reindex`` does.

A recording that was interrupted leaves a bag without its index (``index_pos`` 0, no connection and
chunk-info records at the end), and a damaged file may hold an index that points nowhere. The records
themselves still say everything: walking them from the start, each chunk is decompressed (none, bz2 or
lz4) and its connection and message records are read. The walk stops at the first record that does not
parse or decompress (a truncated last chunk, a damaged length); what came before is read, and a note
says how many messages were recovered and where the walk stopped.
"""

from __future__ import annotations

import bz2
import heapq
import mmap
import struct
from collections import Counter
from collections.abc import Collection, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import lz4.frame
from rosbags.typesys.msg import normalize_msgtype

from mplog.io.storage import Channel, StorageDamage, typestore_from_definitions

MAGIC = b"#ROSBAG V2.0\n"
OP_MESSAGE, OP_BAG_HEADER, OP_INDEX, OP_CHUNK, OP_CHUNK_INFO, OP_CONNECTION = 2, 3, 4, 5, 6, 7
MAX_HEADER = 1 << 20
"""A record header longer than this (1 MiB) is taken as damage, not allocated."""


def _fields(header: bytes) -> dict[str, bytes]:
    """A record header's ``name=value`` fields."""
    out: dict[str, bytes] = {}
    pos = 0
    while pos < len(header):
        if pos + 4 > len(header):
            raise ValueError("a header field runs past the header")
        (size,) = struct.unpack_from("<I", header, pos)
        pos += 4
        item = header[pos : pos + size]
        if len(item) != size or b"=" not in item:
            raise ValueError("a malformed header field")
        name, value = item.split(b"=", 1)
        out[name.decode("latin-1")] = value
        pos += size
    return out


def read_records(data: bytes | memoryview, base: int = 0) -> Iterator[tuple[int, dict[str, bytes], int, int]]:
    """``(offset, header fields, data start, data length)`` of the records in ``data``; raises
    ``StorageDamage`` (with the file offset ``base`` + position) at the first that does not parse."""
    pos, end = 0, len(data)
    while pos < end:
        try:
            if pos + 4 > end:
                raise ValueError("a record header length is cut off")
            (hlen,) = struct.unpack_from("<I", data, pos)
            if hlen > MAX_HEADER or pos + 4 + hlen + 4 > end:
                raise ValueError("a record header runs past the end")
            fields = _fields(bytes(data[pos + 4 : pos + 4 + hlen]))
            (dlen,) = struct.unpack_from("<I", data, pos + 4 + hlen)
            start = pos + 8 + hlen
            if "op" not in fields or len(fields["op"]) != 1:
                raise ValueError("a record without an op code")
        except (ValueError, struct.error) as exc:
            raise StorageDamage(str(exc), base + pos) from None
        yield pos, fields, start, dlen
        pos = start + dlen


def _u32(fields: dict[str, bytes], name: str) -> int:
    value = fields.get(name, b"")
    if len(value) != 4:
        raise ValueError(f"field {name} is not a uint32")
    return struct.unpack("<I", value)[0]


def _time(fields: dict[str, bytes]) -> int:
    value = fields.get("time", b"")
    if len(value) != 8:
        raise ValueError("a message without a time")
    sec, nsec = struct.unpack("<II", value)
    return sec * 1_000_000_000 + nsec


@dataclass
class _Chunk:
    offset: int
    """File offset of the chunk record."""
    data_start: int
    data_length: int
    compression: str
    counts: Counter[int] = field(default_factory=Counter)
    """Messages per connection id."""


@dataclass
class _Connection:
    topic: str
    msgtype: str
    definition: str


class Ros1ScanStorage:
    """A ROS 1 bag read by walking its records; ``reason`` says why the index was not used."""

    kind = "ros1"

    def __init__(self, path: Path, reason: str) -> None:
        self.path = path
        self._file = path.open("rb")
        self.notes: list[str] = []
        self._connections: dict[int, _Connection] = {}
        self._chunks: list[_Chunk] = []
        self._span: tuple[int, int] | None = None
        try:
            stopped = self._scan()
        except BaseException:
            self._file.close()
            raise
        counts: Counter[int] = Counter()
        for chunk in self._chunks:
            counts.update(chunk.counts)
        total = sum(counts.values())
        if total == 0:
            self._file.close()
            where = f"; the records stop parsing at byte {stopped.offset} ({stopped})" if stopped else ""
            raise StorageDamage(
                f"{reason}, and scanning its chunks recovered no message{where}; nothing in it can be read", None
            )
        assert self._span is not None  # there are messages
        self.start_ns, self.end_ns = self._span
        by_topic: dict[str, list[int]] = {}
        for cid, conn in self._connections.items():
            by_topic.setdefault(conn.topic, []).append(cid)
        self._ids: dict[str, list[int]] = by_topic
        self.channels = {
            topic: Channel(topic, self._connections[ids[0]].msgtype, sum(counts[i] for i in ids), "ros1")
            for topic, ids in by_topic.items()
        }
        definitions = {c.msgtype: ("msg", c.definition) for c in self._connections.values()}
        self.typestore = typestore_from_definitions(definitions, set(definitions))
        note = (
            f"{reason}: scanned its chunks as `rosbag reindex` would and recovered {total} messages "
            f"in {len(self._chunks)} chunks"
        )
        if stopped is not None:
            note += f"; the rest is lost (the records stop parsing at byte {stopped.offset}: {stopped})"
        self.notes.append(note)

    def _scan(self) -> StorageDamage | None:
        """Walk the file's records; the damage that stopped the walk, or None if it reached the end."""
        data = memoryview(mmap.mmap(self._file.fileno(), 0, access=mmap.ACCESS_READ))
        if bytes(data[: len(MAGIC)]) != MAGIC:
            return StorageDamage("not a ROS 1 bag of format 2.0", 0)
        try:
            for pos, fields, start, length in read_records(data[len(MAGIC) :], len(MAGIC)):
                offset = pos + len(MAGIC)
                start += len(MAGIC)
                op = fields["op"][0]
                if start + length > len(data):
                    if op == OP_CHUNK:
                        self._chunk(fields, offset, start, len(data) - start, data)
                    return StorageDamage("the file ends inside a record (a truncated recording)", offset)
                if op == OP_CHUNK:
                    self._chunk(fields, offset, start, length, data)
                elif op == OP_CONNECTION:
                    self._connection(fields, bytes(data[start : start + length]))
        except StorageDamage as damage:
            return damage
        return None

    def _connection(self, fields: dict[str, bytes], data: bytes) -> None:
        try:
            cid = _u32(fields, "conn")
            topic = fields["topic"].decode()
            details = _fields(data)
            msgtype = normalize_msgtype(details["type"].decode())
            definition = details.get("message_definition", b"").decode()
        except (ValueError, KeyError, UnicodeDecodeError):
            return  # a damaged connection record: its messages stay unread
        if topic and cid not in self._connections:
            self._connections[cid] = _Connection("/" + topic.lstrip("/"), msgtype, definition)

    def _chunk(self, fields: dict[str, bytes], offset: int, start: int, length: int, data: memoryview) -> None:
        """Read one chunk's records (keeping what parses before any damage inside it)."""
        compression = fields.get("compression", b"none").decode("latin-1")
        chunk = _Chunk(offset, start, length, compression)
        try:
            inner = _decompress(compression, data[start : start + length])
        except StorageDamage as damage:
            damage.offset = offset
            raise
        try:
            for _, rec, rstart, rlen in read_records(inner):
                op = rec["op"][0]
                if rstart + rlen > len(inner):
                    break
                if op == OP_CONNECTION:
                    self._connection(rec, bytes(inner[rstart : rstart + rlen]))
                elif op == OP_MESSAGE:
                    t = _time(rec)
                    chunk.counts[_u32(rec, "conn")] += 1
                    self._span = (t, t) if self._span is None else (min(self._span[0], t), max(self._span[1], t))
        except (StorageDamage, ValueError):
            pass  # the chunk's records end in damage: keep those before it
        if chunk.counts:
            self._chunks.append(chunk)

    def raw_messages(self, topics: Collection[str]) -> Iterator[tuple[str, int, bytes]]:
        ids = {cid: topic for topic in topics for cid in self._ids.get(topic, [])}
        per_chunk = (self._chunk_messages(c, ids) for c in self._chunks if any(i in c.counts for i in ids))
        yield from heapq.merge(*per_chunk, key=lambda item: item[1])

    def _chunk_messages(self, chunk: _Chunk, ids: dict[int, str]) -> Iterator[tuple[str, int, bytes]]:
        self._file.seek(chunk.data_start)
        inner = _decompress(chunk.compression, self._file.read(chunk.data_length))
        found = []
        try:
            for _, rec, start, length in read_records(inner):
                if start + length > len(inner):
                    break
                if rec["op"][0] == OP_MESSAGE and (cid := _u32(rec, "conn")) in ids:
                    found.append((ids[cid], _time(rec), bytes(inner[start : start + length])))
        except (StorageDamage, ValueError):
            pass  # as in the scan: what parses before the damage
        found.sort(key=lambda item: item[1])
        yield from found

    def close(self) -> None:
        self._file.close()


def _decompress(compression: str, data: bytes | memoryview) -> bytes:
    """A chunk's records; a chunk cut short decompresses as far as its data goes (bz2, none)."""
    try:
        if compression == "none":
            return bytes(data)
        if compression == "bz2":
            decompressor = bz2.BZ2Decompressor()
            return decompressor.decompress(bytes(data))
        if compression == "lz4":
            decompressor = lz4.frame.LZ4FrameDecompressor()
            return decompressor.decompress(bytes(data))
    except (OSError, ValueError, RuntimeError, EOFError) as exc:
        raise StorageDamage(f"a {compression} chunk does not decompress ({exc})") from None
    raise StorageDamage(f"a chunk compressed with {compression!r}, which ROS 1 does not define")
