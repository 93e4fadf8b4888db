"""Commands and poses out of a bag as time series (small topics, kept whole while scans stream past).

Times must not go backwards on a topic: a bag whose stamps do is refused with the topic and the
message index, since nothing later could pair commands with motion correctly.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mplog.errors import BagError, InputError
from mplog.geometry import FloatArray
from mplog.io.bag import Bag, TopicInfo
from mplog.io.messages import command_of, message_time, pose_of
from mplog.timeseries import Commands


def check_forward(topic: str, index: int, t: float, previous: float | None, strictly: bool = False) -> None:
    """A ``BagError`` if message ``index`` of ``topic`` is stamped before the one before it (``strictly``: or at
    the same time, which two scans never are)."""
    if strictly and previous is not None and t == previous:
        raise BagError(
            f"{topic}: messages {index - 1} and {index} carry the same header stamp ({t:.6f} s), as from a driver "
            "whose clock is frozen; pass --clock receive to use the bag's receive times"
        )
    if previous is not None and t < previous:
        raise BagError(
            f"{topic}: time goes backwards at message {index} ({t:.6f} s after {previous:.6f} s); "
            "the bag's stamps are inconsistent (try --clock receive if only the header stamps are wrong)"
        )


class SeriesCollector:
    """Collects a command topic and a pose topic from messages handed to ``take``."""

    def __init__(self, commands: TopicInfo | None, poses: TopicInfo | None, clock: str) -> None:
        self.command_topic, self.pose_topic, self.clock = commands, poses, clock
        self.cmd_t: list[float] = []
        self.cmd_vw: list[tuple[float, float]] = []
        self.pose_t: list[float] = []
        self.poses: list[FloatArray] = []

    @property
    def names(self) -> list[str]:
        return sorted({t.name for t in (self.command_topic, self.pose_topic) if t is not None})

    def take(self, topic: str, receive: int, msg: Any) -> None:
        t = message_time(msg, receive, self.clock)
        if self.command_topic is not None and topic == self.command_topic.name:
            check_forward(topic, len(self.cmd_t), t, self.cmd_t[-1] if self.cmd_t else None)
            self.cmd_t.append(t)
            self.cmd_vw.append(command_of(msg, self.command_topic.msgtype))
        if self.pose_topic is not None and topic == self.pose_topic.name:
            check_forward(topic, len(self.pose_t), t, self.pose_t[-1] if self.pose_t else None)
            try:
                self.poses.append(pose_of(msg, self.pose_topic.msgtype))
            except InputError as exc:
                raise BagError(f"{topic}: message {len(self.pose_t)}: {exc}") from None
            self.pose_t.append(t)

    def read_all(self, bag: Bag) -> None:
        """Take every message of the collector's topics from ``bag``."""
        for item in bag.messages(self.names):
            self.take(*item)

    def commands(self) -> Commands | None:
        if self.command_topic is None:
            return None
        vw = np.asarray(self.cmd_vw, dtype=float).reshape(-1, 2)
        return Commands(np.asarray(self.cmd_t), vw[:, 0], vw[:, 1])

    def pose_series(self) -> tuple[FloatArray, FloatArray]:
        """Times (N,) and 4 x 4 poses (N, 4, 4) of the pose topic."""
        if not self.poses:
            return np.zeros(0), np.zeros((0, 4, 4))
        return np.asarray(self.pose_t), np.stack(self.poses)


def read_poses(bag: Bag, topic: TopicInfo, clock: str = "header") -> tuple[FloatArray, FloatArray]:
    """Times (N,) and 4 x 4 poses (N, 4, 4) of one pose topic."""
    collector = SeriesCollector(None, topic, clock)
    collector.read_all(bag)
    return collector.pose_series()
