"""What a bag holds and what ``mplog extract`` would take from it (``mplog info``).

Counts, types and the bag's span come from the bag's index, so this is quick on any size of bag.
Rates are measured over each topic's first messages (up to ``RATE_SAMPLE``), read from the start of
the bag until every topic has that many; only the first scan is decoded, to tell its points and
whether its points carry times.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mplog.errors import BagError
from mplog.io.bag import Bag, TopicInfo, open_bag
from mplog.io.clock import choose_clocks
from mplog.io.messages import SCAN_TYPES, message_time
from mplog.io.pointcloud import scan_decoder
from mplog.io.topics import (
    TopicChoice,
    choose_command_topic,
    choose_ground_truth_topic,
    choose_pose_topic,
    choose_scan_topic,
)

RATE_SAMPLE = 50


def _rates(bag: Bag) -> dict[str, float]:
    """Mean message rate (Hz) of each topic over its first ``RATE_SAMPLE`` messages."""
    first: dict[str, int] = {}
    seen: dict[str, tuple[int, int]] = {}
    wanted = {name: min(t.count, RATE_SAMPLE) for name, t in bag.topics.items() if t.count > 1}
    for topic, ns in bag.receive_times(list(wanted)):
        if topic not in wanted:
            continue
        first.setdefault(topic, ns)
        n = seen.get(topic, (0, ns))[0] + 1
        seen[topic] = (n, ns)
        if n >= wanted[topic]:
            del wanted[topic]
            if not wanted:
                break
    return {
        topic: (n - 1) / ((last - first[topic]) * 1e-9)
        for topic, (n, last) in seen.items()
        if n > 1 and last > first[topic]
    }


def _choice(choice: TopicChoice | None) -> dict[str, Any] | None:
    if choice is None:
        return None
    return {
        "topic": choice.topic.name,
        "type": choice.topic.msgtype,
        "alternatives": list(choice.others),
        "reason": choice.reason,
    }


def _why_no_scans(bag: Bag) -> str:
    """Why no topic of the bag can serve as extract's scans, in one sentence."""
    wanted = " or ".join(SCAN_TYPES)
    empty = [t.name for t in bag.topics_of_type(SCAN_TYPES) if t.count == 0]
    if empty:
        return f"{', '.join(empty)} {'has' if len(empty) == 1 else 'have'} no messages"
    others = [
        f"{t.name} ({t.msgtype})" for t in bag.topics.values() if "scan" in t.msgtype.lower() or "Point" in t.msgtype
    ]
    if others:
        verb = "is" if len(others) == 1 else "are"
        return f"{', '.join(sorted(others))} {verb} not a scan type extract reads ({wanted})"
    return f"the bag has no {wanted} topic"


def bag_overview(
    path: str | Path,
    scan_topic: str | None = None,
    cmd_topic: str | None = None,
    pose_topic: str | None = None,
    clock: str = "auto",
) -> dict[str, Any]:
    """Topics (type, count, mean rate), span, storage, what reading it took, and the topics and clocks
    extract would use (with the same topic and clock options), as plain data."""
    with open_bag(path) as bag:
        duration = bag.duration
        topics = _topic_rows(bag)
        scan = choose_scan_topic(bag, scan_topic)
        commands = choose_command_topic(bag, cmd_topic)
        poses = choose_pose_topic(bag, pose_topic) if pose_topic else None
        truth = _ground_truth(bag)
        clocks = choose_clocks(bag, _timed_topics(bag, scan, commands, poses), clock)
        overview: dict[str, Any] = {
            "bag": str(path),
            "storage": bag.storage,
            "messages": bag.message_count,
            "start": bag.start_time,
            "end": bag.end_time,
            "duration": duration,
            "topics": topics,
            "notes": bag.notes,
            "extract_would_use": {
                "scans": _choice(scan),
                "commands": _choice(commands),
                "poses": _choice(poses),
                "ground_truth": _choice(truth),
                "tf_static": "/tf_static" if "/tf_static" in bag.topics else None,
                "clocks": {name: c.to_dict() for name, c in clocks.items()},
            },
        }
        if scan is None:
            overview["extract_would_use"]["scans_missing"] = _why_no_scans(bag)
        else:
            first = _first_scan(bag, scan, clocks[scan.topic.name].clock)
            if first is not None:
                overview["first_scan"] = first
    return overview


def _topic_rows(bag: Bag) -> list[dict[str, Any]]:
    rates = _rates(bag)
    return [
        {
            "name": t.name,
            "type": t.msgtype,
            "count": t.count,
            "rate_hz": rates.get(t.name),
            "readable": t.readable,
        }
        for t in sorted(bag.topics.values(), key=lambda t: t.name)
    ]


def _ground_truth(bag: Bag) -> TopicChoice | None:
    try:
        return choose_ground_truth_topic(bag)
    except BagError:
        return None


def _timed_topics(
    bag: Bag, scan: TopicChoice | None, commands: TopicChoice | None, poses: TopicChoice | None
) -> list[TopicInfo]:
    """The topics whose clocks extract would choose: the scans, the poses and every command candidate."""
    candidates = [] if commands is None else [commands.topic.name]
    if commands is not None and commands.by_motion:
        candidates += list(commands.others)
    return [c.topic for c in (scan, poses) if c is not None] + [bag.topics[n] for n in candidates]


def _first_scan(bag: Bag, scan: TopicChoice, clock: str) -> dict[str, Any] | None:
    """The first scan, decoded: its frame, points and whether its points carry times."""
    decode = scan_decoder(scan.topic.msgtype)
    for _, receive, msg in bag.messages([scan.topic.name]):
        first = decode(msg, message_time(msg, receive, clock))
        return {
            "frame_id": first.frame_id,
            "points": len(first),
            "dropped_nonfinite": first.dropped,
            "per_point_times": first.times is not None,
            "sweep_seconds": first.end - first.start,
        }
    return None
