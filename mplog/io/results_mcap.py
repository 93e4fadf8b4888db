"""A results MCAP that Foxglove opens: the recovered trajectory as ``nav_msgs/Odometry`` and ``nav_msgs/Path``,
the sensor's path, and the occupancy map as ``nav_msgs/OccupancyGrid``.

Messages are serialized to CDR by rosbags' ROS 2 Humble type store and written with the ``mcap``
library under the ``ros2`` profile, each channel carrying its full ``ros2msg`` schema.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mplog.geometry import FloatArray, se2_to_se3, se3_to_translation_quaternion
from mplog.grid import OccupancyGrid
from mplog.io.atomic import atomic_path
from mplog.timeseries import Trajectory

ODOMETRY_TOPIC = "/mplog/odometry"
PATH_TOPIC = "/mplog/path"
SENSOR_PATH_TOPIC = "/mplog/sensor_path"
MAP_TOPIC = "/mplog/map"


class _Messages:
    """Builds ROS 2 messages from numbers with rosbags' type classes."""

    def __init__(self) -> None:
        from rosbags.typesys import Stores, get_typestore

        self.store = get_typestore(Stores.ROS2_HUMBLE)
        self.types = self.store.types

    def time(self, t: float) -> Any:
        ns = round(t * 1e9)
        return self.types["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def header(self, t: float, frame: str) -> Any:
        return self.types["std_msgs/msg/Header"](stamp=self.time(t), frame_id=frame)

    def pose(self, xyz: FloatArray, q: FloatArray) -> Any:
        T = self.types
        return T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2])),
            orientation=T["geometry_msgs/msg/Quaternion"](x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])),
        )

    def vector(self, x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Any:
        return self.types["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def path(self, t: FloatArray, transforms: FloatArray, frame: str) -> Any:
        T = self.types
        xyz, quat = se3_to_translation_quaternion(transforms)
        poses = [
            T["geometry_msgs/msg/PoseStamped"](header=self.header(ti, frame), pose=self.pose(p, q))
            for ti, p, q in zip(t, xyz, quat, strict=True)
        ]
        return T["nav_msgs/msg/Path"](header=self.header(float(t[-1]), frame), poses=poses)

    def serialize(self, msg: Any) -> bytes:
        return bytes(self.store.serialize_cdr(msg, msg.__msgtype__))


def _body_velocities(trajectory: Trajectory) -> FloatArray:
    """Forward, lateral and yaw velocities (N, 3) in the body frame, by differences (zero for one pose)."""
    n = len(trajectory)
    out = np.zeros((n, 3))
    if n < 2:
        return out
    p = trajectory.poses
    dt = np.gradient(trajectory.t)
    dt[dt <= 0] = np.inf
    dx, dy = np.gradient(p[:, 0]) / dt, np.gradient(p[:, 1]) / dt
    c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
    out[:, 0], out[:, 1] = c * dx + s * dy, -s * dx + c * dy
    out[:, 2] = np.gradient(np.unwrap(p[:, 2])) / dt
    return out


def write_results_mcap(
    path: str | Path,
    trajectory: Trajectory,
    sensor_t: FloatArray,
    sensor_poses: FloatArray,
    grid: OccupancyGrid | None = None,
    map_frame: str = "map",
    base_frame: str = "base_link",
) -> Path:
    """Write the results MCAP atomically: odometry per pose, the base and sensor paths, and the map."""
    from mcap.writer import Writer

    m = _Messages()
    T = m.types
    base = se2_to_se3(trajectory.poses)
    xyz, quat = se3_to_translation_quaternion(base)
    velocity = _body_velocities(trajectory)
    end = float(trajectory.t[-1]) if len(trajectory) else 0.0
    with atomic_path(path) as tmp, tmp.open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="ros2", library="mplog")
        channels: dict[str, int] = {}

        def channel(topic: str, msgtype: str) -> int:
            if topic not in channels:
                text, _ = m.store.generate_msgdef(msgtype, ros_version=2)
                schema = writer.register_schema(msgtype, "ros2msg", text.encode())
                channels[topic] = writer.register_channel(topic, "cdr", schema)
            return channels[topic]

        def write(topic: str, t: float, msg: Any) -> None:
            ns = round(t * 1e9)
            writer.add_message(channel(topic, msg.__msgtype__), ns, m.serialize(msg), ns)

        covariance = np.zeros(36)
        for i, ti in enumerate(trajectory.t):
            odom = T["nav_msgs/msg/Odometry"](
                header=m.header(float(ti), map_frame),
                child_frame_id=base_frame,
                pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=m.pose(xyz[i], quat[i]), covariance=covariance),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](
                        linear=m.vector(velocity[i, 0], velocity[i, 1]), angular=m.vector(z=velocity[i, 2])
                    ),
                    covariance=covariance,
                ),
            )
            write(ODOMETRY_TOPIC, float(ti), odom)
        if len(trajectory):
            write(PATH_TOPIC, end, m.path(trajectory.t, base, map_frame))
        if len(sensor_t):
            write(SENSOR_PATH_TOPIC, float(sensor_t[-1]), m.path(np.asarray(sensor_t), sensor_poses, map_frame))
        if grid is not None:
            rows, cols = grid.shape
            info = T["nav_msgs/msg/MapMetaData"](
                map_load_time=m.time(end),
                resolution=float(grid.resolution),
                width=cols,
                height=rows,
                origin=m.pose(np.array([grid.origin[0], grid.origin[1], 0.0]), np.array([0.0, 0.0, 0.0, 1.0])),
            )
            msg = T["nav_msgs/msg/OccupancyGrid"](
                header=m.header(end, map_frame), info=info, data=grid.data.reshape(-1).astype(np.int8)
            )
            write(MAP_TOPIC, end, msg)
        writer.finish()
    return Path(path)
