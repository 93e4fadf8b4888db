"""MCAP files rosbags cannot read, through the ``mcap`` library: the ROS 1 profile (what converting a
ROS 1 bag to MCAP gives: ``ros1msg`` schemas, ``ros1`` message encoding) and files without a usable
summary (an interrupted recording, a damaged index).

Where the summary section is there and parses, counts and span come from its statistics and every
read streams the data section; otherwise one pass over the records finds the channels and counts, as
``mcap recover`` would, and a note says how many messages were recovered and where the records stop.
Chunks may be compressed with zstd or lz4 (the ``mcap`` library decompresses both).
"""

from __future__ import annotations

import heapq
from collections import Counter
from collections.abc import Collection, Iterator
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel as McapChannel
from mcap.records import Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.typesys.msg import normalize_msgtype

from mplog.io.storage import Channel, StorageDamage, typestore_from_definitions

RECORD_LIMIT = 1 << 30
"""A record claiming more than 1 GiB is taken as damage, not allocated."""
ENCODINGS = {"cdr": "cdr", "ros1": "ros1"}
SCHEMA_FORMATS = {"ros2msg": "msg", "ros1msg": "msg", "ros2idl": "idl"}


class McapStorage:
    """An MCAP file read record by record."""

    kind = "mcap"

    def __init__(self, path: Path, reason: str = "") -> None:
        self.path = path
        self.notes: list[str] = []
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, McapChannel] = {}
        counts, span, stopped = self._summary_counts()
        self._recovered = recovered = counts is None
        if counts is None:
            counts, span, stopped = self._scan()
        usable = {cid: ch for cid, ch in self._channels.items() if ch.message_encoding in ENCODINGS}
        self.channels: dict[str, Channel] = {}
        self._ids: dict[str, list[int]] = {}
        definitions: dict[str, tuple[str, str]] = {}
        for cid, ch in sorted(usable.items()):
            schema = self._schemas.get(ch.schema_id)
            if schema is None:
                continue
            msgtype = normalize_msgtype(schema.name)
            if schema.encoding in SCHEMA_FORMATS and schema.data:
                definitions[msgtype] = (SCHEMA_FORMATS[schema.encoding], schema.data.decode(errors="replace"))
            previous = self.channels.get(ch.topic)
            total = counts.get(cid, 0) + (previous.count if previous else 0)
            self.channels[ch.topic] = Channel(ch.topic, msgtype, total, ENCODINGS[ch.message_encoding])
            self._ids.setdefault(ch.topic, []).append(cid)
        self.typestore = typestore_from_definitions(definitions, {c.msgtype for c in self.channels.values()})
        self.start_ns, self.end_ns = span
        total = sum(c.count for c in self.channels.values())
        if recovered:
            where = f" (the records stop parsing at byte {stopped.offset}: {stopped})" if stopped else ""
            if total == 0:
                raise StorageDamage(f"{reason or 'no usable summary'}; scanning its records found no message{where}")
            self.notes.append(
                f"{reason or 'no usable summary section'}: scanned its records as `mcap recover` would and "
                f"recovered {total} messages{where}"
            )
        profiles = {ch.message_encoding for ch in usable.values()}
        if "ros1" in profiles:
            self.notes.append("an MCAP file of the ROS 1 profile (ros1msg schemas): messages read as ROS 1")

    def _summary_counts(self) -> tuple[dict[int, int] | None, tuple[int, int], StorageDamage | None]:
        """Per-channel counts and the span from the summary's statistics, or None without a usable summary."""
        try:
            with self.path.open("rb") as f:
                summary = make_reader(f).get_summary()
        except Exception:  # any damage to the footer or summary: fall back on scanning
            return None, (0, 0), None
        if summary is None or summary.statistics is None:
            return None, (0, 0), None
        self._schemas, self._channels = dict(summary.schemas), dict(summary.channels)
        stats = summary.statistics
        return dict(stats.channel_message_counts), (stats.message_start_time, stats.message_end_time), None

    def _scan(self) -> tuple[dict[int, int], tuple[int, int], StorageDamage | None]:
        counts: Counter[int] = Counter()
        first, last = None, 0
        stopped = None
        for item in self._records(None):
            if isinstance(item, StorageDamage):
                stopped = item
                break
            first = item.log_time if first is None else min(first, item.log_time)
            last = max(last, item.log_time)
            counts[item.channel_id] += 1
        return dict(counts), (first or 0, last), stopped

    def _records(self, channel_ids: set[int] | None) -> Iterator[Message | StorageDamage]:
        """The messages of ``channel_ids`` (every channel with None) in file order, then the damage that
        stopped the walk, if any. Schema and channel records met on the way are remembered."""
        with self.path.open("rb") as f:
            reader = StreamReader(f, record_size_limit=RECORD_LIMIT)
            try:
                for record in reader.records:
                    if isinstance(record, Schema):
                        self._schemas.setdefault(record.id, record)
                    elif isinstance(record, McapChannel):
                        self._channels.setdefault(record.id, record)
                    elif isinstance(record, Message) and (channel_ids is None or record.channel_id in channel_ids):
                        yield record
            except (McapError, ValueError, EOFError, OSError, RuntimeError, KeyError, IndexError) as exc:
                # what the mcap library raises on a cut or damaged record (zstd and lz4 raise their own)
                yield StorageDamage(" ".join(str(exc).split()) or type(exc).__name__, f.tell())

    def raw_messages(self, topics: Collection[str]) -> Iterator[tuple[str, int, bytes]]:
        """In log-time order: the data section is read in file order and merged in windows of one chunk's
        worth, which is what rosbag2 writes (each chunk in time order, chunks in sequence)."""
        ids = {cid: topic for topic in topics for cid in self._ids.get(topic, [])}
        if not ids:
            return
        pending: list[tuple[int, int, str, bytes]] = []
        for order, item in enumerate(self._records(set(ids))):
            if isinstance(item, StorageDamage):
                if not self._recovered:
                    raise item  # the summary promised more: the data section is damaged
                break  # the scan has said where the file stops; the messages before it are read
            heapq.heappush(pending, (item.log_time, order, ids[item.channel_id], bytes(item.data)))
            if len(pending) > 256:
                t, _, topic, data = heapq.heappop(pending)
                yield topic, t, data
        while pending:
            t, _, topic, data = heapq.heappop(pending)
            yield topic, t, data

    def close(self) -> None:
        """Nothing stays open between reads."""
