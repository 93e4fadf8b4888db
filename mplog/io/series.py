"""Commands and poses out of a bag as time series (small topics, kept whole while scans stream past).

Times must not go backwards on a topic: a bag whose stamps do is refused with the topic and the
message index, since nothing later could pair commands with motion correctly.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from mplog.errors import BagError, InputError
from mplog.geometry import FloatArray
from mplog.io.bag import Bag, TopicInfo
from mplog.io.messages import command_of, message_time, pose_of
from mplog.timeseries import Commands


def check_forward(topic: str, index: int, t: float, previous: float | None) -> None:
    """A ``BagError`` if message ``index`` of ``topic`` is stamped before the one before it."""
    if previous is not None and t < previous:
        raise BagError(
            f"{topic}: time goes backwards at message {index} ({t:.6f} s after {previous:.6f} s); "
            "the bag's stamps are inconsistent (try --clock receive if only the header stamps are wrong)"
        )


class SeriesCollector:
    """Collects command topics and a pose topic from messages handed to ``take``.

    ``clock`` is one clock for every topic or a clock per topic name (``io.clock.choose_clocks``). Several
    command topics can be collected at once, for the choice of the one that drove the robot.
    """

    def __init__(
        self,
        commands: TopicInfo | Sequence[TopicInfo] | None,
        poses: TopicInfo | None,
        clock: str | Mapping[str, str],
    ) -> None:
        listed = [] if commands is None else [commands] if isinstance(commands, TopicInfo) else list(commands)
        self.command_topics = {t.name: t for t in listed}
        self.command_topic = listed[0] if listed else None
        self.pose_topic, self.clock = poses, clock
        self._cmd: dict[str, tuple[list[float], list[tuple[float, float]]]] = {t.name: ([], []) for t in listed}
        self.pose_t: list[float] = []
        self.poses: list[FloatArray] = []

    @property
    def names(self) -> list[str]:
        return sorted({*self.command_topics, *([self.pose_topic.name] if self.pose_topic else [])})

    def _clock(self, topic: str) -> str:
        return self.clock if isinstance(self.clock, str) else self.clock.get(topic, "header")

    def take(self, topic: str, receive: int, msg: Any) -> None:
        t = message_time(msg, receive, self._clock(topic))
        if topic in self.command_topics:
            times, values = self._cmd[topic]
            check_forward(topic, len(times), t, times[-1] if times else None)
            times.append(t)
            values.append(command_of(msg, self.command_topics[topic].msgtype))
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

    def commands(self, topic: str | None = None) -> Commands | None:
        """The commands of ``topic`` (default: the first command topic), or None without one."""
        name = topic or (self.command_topic.name if self.command_topic else None)
        if name is None:
            return None
        times, values = self._cmd[name]
        vw = np.asarray(values, dtype=float).reshape(-1, 2)
        return Commands(np.asarray(times), vw[:, 0], vw[:, 1])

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
