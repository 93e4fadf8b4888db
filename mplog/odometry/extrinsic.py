"""Where the lidar sits on the robot: the base_link -> sensor transform from ``/tf_static`` transforms.

Static transforms form a tree; the extrinsic is the chain from the base frame up to the common root
and down to the sensor frame, so a sensor mounted through intermediate frames (base_link -> top_plate
-> velodyne) is found as well as a direct one.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from mplog.errors import BagError
from mplog.geometry import FloatArray


def _to_root(frame: str, parents: dict[str, tuple[str, FloatArray]]) -> tuple[list[str], FloatArray]:
    """The frames from ``frame`` up to its root, and root_T_frame."""
    chain, transform = [frame], np.eye(4)
    while chain[-1] in parents:
        parent, parent_t_child = parents[chain[-1]]
        if parent in chain:
            raise BagError(f"/tf_static has a loop through frame {parent}")
        transform = parent_t_child @ transform
        chain.append(parent)
    return chain, transform


def static_extrinsic(
    transforms: Iterable[tuple[str, str, FloatArray]], base_frame: str, sensor_frame: str
) -> FloatArray | None:
    """base_T_sensor from ``(parent, child, parent_T_child)`` triples, or None if the frames are not linked."""
    parents = {child: (parent, t) for parent, child, t in transforms}
    base_frame, sensor_frame = base_frame.lstrip("/"), sensor_frame.lstrip("/")
    if base_frame == sensor_frame:
        return np.eye(4)
    base_chain, root_t_base = _to_root(base_frame, parents)
    sensor_chain, root_t_sensor = _to_root(sensor_frame, parents)
    if base_chain[-1] != sensor_chain[-1]:
        return None
    return np.linalg.inv(root_t_base) @ root_t_sensor
