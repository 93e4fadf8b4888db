"""Which clock times each topic: its header stamps, or the times the bag received its messages.

Header stamps say when a scan or a command was taken and are the better time where they are sound. Real
drivers get them wrong in three ways: every stamp zero (never filled in), one frozen stamp repeated
(a driver that stamps once), and stamps on another clock than the rest of the bag (a sensor's own clock
from its boot, simulated time in a bag recorded on wall time). With ``--clock auto`` (the default) each
topic's first ``SAMPLE`` messages are compared with their receive times, and a topic whose stamps show
one of these falls back on receive times, which all share the recorder's one clock. The decision and
its reason are kept per topic (``summary.json`` records them).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mplog.errors import InputError
from mplog.io.bag import Bag, TopicInfo
from mplog.io.messages import stamp_seconds

CLOCKS = ("auto", "header", "receive")
SAMPLE = 50
"""Messages per topic compared with their receive times."""
MAX_OFFSET = 1.0
"""Seconds: a median lag of header stamps behind (or ahead of) receive times beyond this is another clock.
Transport and driver latency of lidars and commands is tens of milliseconds; a second is far outside it."""
MIN_SPREAD = 0.5
"""The stamps must spread over at least this fraction of the receive times' span, else they are frozen."""


@dataclass(frozen=True)
class ClockChoice:
    clock: str
    """``header`` or ``receive``."""
    reason: str
    """Why, in a few words (for the note and ``summary.json``)."""

    def to_dict(self) -> dict[str, str]:
        return {"clock": self.clock, "reason": self.reason}


def _header_stamp(msg: Any) -> float | None:
    header = getattr(msg, "header", None)
    return None if header is None else stamp_seconds(header.stamp)


def judge_stamps(stamps: Sequence[float], receive: Sequence[float]) -> ClockChoice:
    """The clock for a topic whose first messages have header ``stamps`` and ``receive`` times (seconds)."""
    s, r = np.asarray(stamps, dtype=float), np.asarray(receive, dtype=float)
    if s.size == 0:
        return ClockChoice("header", "no messages to judge")
    if np.all(s == 0.0):
        return ClockChoice("receive", "every header stamp is zero")
    if np.any(s == 0.0):
        return ClockChoice("receive", f"{int(np.count_nonzero(s == 0.0))} of {s.size} header stamps are zero")
    span = float(r.max() - r.min())
    if s.size > 1 and span > 0 and float(s.max() - s.min()) < MIN_SPREAD * span:
        return ClockChoice(
            "receive", f"header stamps frozen ({s.max() - s.min():.3f} s of stamps over {span:.3f} s of receive times)"
        )
    lag = float(np.median(r - s))
    if abs(lag) > MAX_OFFSET:
        return ClockChoice("receive", f"header stamps on another clock ({lag:+.3f} s from the receive times)")
    if np.any(np.diff(s) < 0) and np.count_nonzero(np.diff(s) < 0) > max(1, s.size // 10):
        return ClockChoice("receive", "header stamps go backwards again and again")
    return ClockChoice("header", f"header stamps within {abs(lag):.3f} s of the receive times")


def choose_clocks(bag: Bag, topics: Sequence[TopicInfo], requested: str) -> dict[str, ClockChoice]:
    """The clock of each of ``topics``: ``requested`` as given, or with ``auto`` judged from each topic's
    first messages. Topics without a header (``geometry_msgs/Twist``) always use receive times."""
    if requested not in CLOCKS:
        raise InputError(f"--clock must be one of {', '.join(CLOCKS)}, got {requested!r}")
    if requested != "auto":
        return {t.name: ClockChoice(requested, "as --clock asks") for t in topics}
    stamps: dict[str, list[float]] = {t.name: [] for t in topics}
    receive: dict[str, list[float]] = {t.name: [] for t in topics}
    headerless: set[str] = set()
    limit = {t.name: min(t.count, SAMPLE) for t in topics if t.count > 0}
    wanted = set(limit)
    for topic, ns, msg in bag.messages(sorted(wanted)) if wanted else ():
        if topic not in wanted:
            continue
        stamp = _header_stamp(msg)
        if stamp is None:
            headerless.add(topic)
            wanted.discard(topic)
        else:
            stamps[topic].append(stamp)
            receive[topic].append(ns * 1e-9)
            if len(stamps[topic]) >= limit[topic]:
                wanted.discard(topic)
        if not wanted:
            break
    choices = {}
    for t in topics:
        if t.name in headerless:
            choices[t.name] = ClockChoice("receive", "the message type has no header")
        else:
            choices[t.name] = judge_stamps(stamps[t.name], receive[t.name])
    return choices
