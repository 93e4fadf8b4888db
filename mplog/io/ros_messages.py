"""ROS messages from numpy: the handful of message types mplog writes, for ROS 2 (Humble) or ROS 1 (Noetic).

The two distributions spell these messages the same except the ROS 1 header's ``seq``, so one builder,
bound to a rosbags typestore, makes them for either. Time is int64 nanoseconds at this boundary.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mplog.geometry import se3_to_translation_quaternion

POINTFIELD_TYPES: dict[int, str] = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
"""sensor_msgs/PointField datatype codes and the numpy types they stand for."""
_POINTFIELD_CODES = {np.dtype(v): k for k, v in POINTFIELD_TYPES.items()}

_ZERO_COVARIANCE = np.zeros(36)


class RosMessages:
    """Builds messages with the classes of one typestore (``ros1`` adds the header ``seq``)."""

    def __init__(self, typestore: object, ros1: bool) -> None:
        self.types = typestore.types  # type: ignore[attr-defined]
        self.ros1 = ros1

    def time(self, t_ns: int) -> object:
        sec, nanosec = divmod(int(t_ns), 1_000_000_000)
        return self.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)

    def header(self, t_ns: int, frame_id: str) -> object:
        header = self.types["std_msgs/msg/Header"]
        if self.ros1:
            return header(seq=0, stamp=self.time(t_ns), frame_id=frame_id)
        return header(stamp=self.time(t_ns), frame_id=frame_id)

    def vector3(self, xyz: ArrayLike) -> object:
        x, y, z = (float(c) for c in np.asarray(xyz, dtype=float))
        return self.types["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)

    def twist(self, v: float, w: float) -> object:
        """A planar twist: ``v`` along x (m/s), ``w`` about z (rad/s)."""
        return self.twist3((v, 0.0, 0.0), (0.0, 0.0, w))

    def twist3(self, linear: ArrayLike, angular: ArrayLike) -> object:
        return self.types["geometry_msgs/msg/Twist"](linear=self.vector3(linear), angular=self.vector3(angular))

    def twist_stamped(self, t_ns: int, frame_id: str, v: float, w: float) -> object:
        return self.types["geometry_msgs/msg/TwistStamped"](header=self.header(t_ns, frame_id), twist=self.twist(v, w))

    def imu(self, t_ns: int, frame_id: str, linear_acceleration: ArrayLike, angular_velocity: ArrayLike) -> object:
        """sensor_msgs/Imu without an orientation (its covariance's first element -1, REP-145)."""
        unknown = np.zeros(9)
        unknown[0] = -1.0
        return self.types["sensor_msgs/msg/Imu"](
            header=self.header(t_ns, frame_id),
            orientation=self.types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            orientation_covariance=unknown,
            angular_velocity=self.vector3(angular_velocity),
            angular_velocity_covariance=np.zeros(9),
            linear_acceleration=self.vector3(linear_acceleration),
            linear_acceleration_covariance=np.zeros(9),
        )

    def pose(self, transform: ArrayLike) -> object:
        xyz, q = se3_to_translation_quaternion(transform)
        x, y, z = (float(c) for c in xyz)
        qx, qy, qz, qw = (float(c) for c in q)
        position = self.types["geometry_msgs/msg/Point"](x=x, y=y, z=z)
        orientation = self.types["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw)
        return self.types["geometry_msgs/msg/Pose"](position=position, orientation=orientation)

    def odometry(
        self, t_ns: int, frame_id: str, child_frame_id: str, transform: ArrayLike, linear: ArrayLike, angular: ArrayLike
    ) -> object:
        """nav_msgs/Odometry: the child's pose in ``frame_id`` and its twist in the child frame; zero covariance."""
        types = self.types
        pose = types["geometry_msgs/msg/PoseWithCovariance"](pose=self.pose(transform), covariance=_ZERO_COVARIANCE)
        twist = types["geometry_msgs/msg/TwistWithCovariance"](
            twist=self.twist3(linear, angular), covariance=_ZERO_COVARIANCE
        )
        return types["nav_msgs/msg/Odometry"](
            header=self.header(t_ns, frame_id), child_frame_id=child_frame_id, pose=pose, twist=twist
        )

    def joint_state(
        self, t_ns: int, names: Sequence[str], position: ArrayLike, velocity: ArrayLike, frame_id: str = ""
    ) -> object:
        return self.types["sensor_msgs/msg/JointState"](
            header=self.header(t_ns, frame_id),
            name=list(names),
            position=np.asarray(position, dtype=np.float64),
            velocity=np.asarray(velocity, dtype=np.float64),
            effort=np.zeros(0, dtype=np.float64),
        )

    def transform_stamped(self, t_ns: int, parent: str, child: str, transform: ArrayLike) -> object:
        xyz, q = se3_to_translation_quaternion(transform)
        types = self.types
        rotation = types["geometry_msgs/msg/Quaternion"](*(float(c) for c in q))
        tf = types["geometry_msgs/msg/Transform"](translation=self.vector3(xyz), rotation=rotation)
        return types["geometry_msgs/msg/TransformStamped"](
            header=self.header(t_ns, parent), child_frame_id=child, transform=tf
        )

    def tf_message(self, transforms: Sequence[object]) -> object:
        return self.types["tf2_msgs/msg/TFMessage"](transforms=list(transforms))

    def path(self, t_ns: int, frame_id: str, stamps_ns: Sequence[int], transforms: ArrayLike) -> object:
        """nav_msgs/Path of poses (N, 4, 4) in ``frame_id``, each stamped with its own time."""
        poses = [
            self.types["geometry_msgs/msg/PoseStamped"](header=self.header(ns, frame_id), pose=self.pose(tf))
            for ns, tf in zip(stamps_ns, np.asarray(transforms, dtype=float), strict=True)
        ]
        return self.types["nav_msgs/msg/Path"](header=self.header(t_ns, frame_id), poses=poses)

    def string(self, text: str) -> object:
        return self.types["std_msgs/msg/String"](data=text)

    def pointcloud2(self, t_ns: int, frame_id: str, points: NDArray) -> object:
        """An unorganized cloud (height 1) of a structured point array; its fields follow the array's dtype."""
        dtype = points.dtype
        field = self.types["sensor_msgs/msg/PointField"]
        fields = []
        for name in dtype.names or ():
            sub, offset = dtype.fields[name][:2]  # type: ignore[index]
            fields.append(field(name=name, offset=offset, datatype=_POINTFIELD_CODES[sub.newbyteorder("=")], count=1))
        data = np.ascontiguousarray(points).view(np.uint8).reshape(-1)
        return self.types["sensor_msgs/msg/PointCloud2"](
            header=self.header(t_ns, frame_id),
            height=1,
            width=len(points),
            fields=fields,
            is_bigendian=False,
            point_step=dtype.itemsize,
            row_step=dtype.itemsize * len(points),
            data=data,
            is_dense=True,
        )

    def laser_scan(
        self,
        t_ns: int,
        frame_id: str,
        ranges: ArrayLike,
        angle_min: float,
        angle_increment: float,
        time_increment: float,
        scan_time: float,
        range_limits: tuple[float, float],
    ) -> object:
        """A planar scan: ``ranges`` (beams without a return as +inf) from ``angle_min`` by ``angle_increment``."""
        r = np.asarray(ranges, dtype=np.float32)
        return self.types["sensor_msgs/msg/LaserScan"](
            header=self.header(t_ns, frame_id),
            angle_min=float(angle_min),
            angle_max=float(angle_min + angle_increment * (r.size - 1)),
            angle_increment=float(angle_increment),
            time_increment=float(time_increment),
            scan_time=float(scan_time),
            range_min=float(range_limits[0]),
            range_max=float(range_limits[1]),
            ranges=r,
            intensities=np.zeros(0, dtype=np.float32),
        )
