"""Where the lidar sits on the robot: the base_link -> sensor transform from the bag's transforms.

Transforms form a tree; the extrinsic is the chain from the base frame up to the common root and down to
the sensor frame, so a sensor mounted through intermediate frames (base_link -> top_plate -> velodyne) is
found as well as a direct one. ROS 2 robots publish the mounting on ``/tf_static``; ROS 1 robots often on
``/tf`` (robot_state_publisher before tf2, or a static_transform_publisher node repeating it), so both are
read: ``/tf`` over its first ``TF_WINDOW`` seconds (a repeated mounting shows up within them; reading all of
a long log's ``/tf`` would cost more than the rest), ``/tf_static`` whole, and ``/tf_static`` wins where both
give a frame's parent.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from mplog.errors import BagError
from mplog.geometry import FloatArray
from mplog.io.bag import Bag
from mplog.io.messages import transforms_of
from mplog.io.topics import TF_STATIC, tf_topics

TF_WINDOW = 5.0
"""Seconds of ``/tf`` read for the mounting."""

Transform = tuple[str, str, FloatArray]
"""(parent frame, child frame, parent_T_child)."""


@dataclass(frozen=True)
class Mounting:
    """The transforms a bag gives, by the topic that gave them."""

    static: list[Transform]
    dynamic: list[Transform]

    def extrinsic(self, base_frame: str, sensor_frame: str) -> tuple[FloatArray, str] | None:
        """base_T_sensor and the topics it came from, or None where the frames are not linked."""
        found = static_extrinsic(self.static, base_frame, sensor_frame)
        if found is not None:
            return found, TF_STATIC
        found = static_extrinsic([*self.dynamic, *self.static], base_frame, sensor_frame)
        if found is None:
            return None
        return found, "/tf" if not self.static else "/tf and /tf_static"


def read_mounting(bag: Bag) -> Mounting:
    """The transforms of ``/tf_static`` and of the first ``TF_WINDOW`` seconds of ``/tf``."""
    static: list[Transform] = []
    dynamic: list[Transform] = []
    for topic in tf_topics(bag):
        first: int | None = None
        for _, receive, msg in bag.messages([topic.name]):
            if topic.name == TF_STATIC:
                static.extend(transforms_of(msg))
                continue
            first = receive if first is None else first
            if (receive - first) * 1e-9 > TF_WINDOW:
                break
            dynamic.extend(transforms_of(msg))
    return Mounting(static, dynamic)


def _to_root(frame: str, parents: dict[str, tuple[str, FloatArray]]) -> tuple[list[str], FloatArray]:
    """The frames from ``frame`` up to its root, and root_T_frame."""
    chain, transform = [frame], np.eye(4)
    while chain[-1] in parents:
        parent, parent_t_child = parents[chain[-1]]
        if parent in chain:
            raise BagError(f"the bag's transforms have a loop through frame {parent}")
        transform = parent_t_child @ transform
        chain.append(parent)
    return chain, transform


def static_extrinsic(transforms: Iterable[Transform], base_frame: str, sensor_frame: str) -> FloatArray | None:
    """base_T_sensor from ``(parent, child, parent_T_child)`` triples (a later one wins for a child), or None if
    the frames are not linked."""
    parents = {child: (parent, t) for parent, child, t in transforms}
    base_frame, sensor_frame = base_frame.lstrip("/"), sensor_frame.lstrip("/")
    if base_frame == sensor_frame:
        return np.eye(4)
    base_chain, root_t_base = _to_root(base_frame, parents)
    sensor_chain, root_t_sensor = _to_root(sensor_frame, parents)
    if base_chain[-1] != sensor_chain[-1]:
        return None
    return np.linalg.inv(root_t_base) @ root_t_sensor
