"""Plain numbers out of ROS messages: stamps, velocity commands, poses and static transforms.

Which message types carry what is written down once here, so topic detection (``io.topics``) and the
readers agree: a command is the twist of a ``Twist``, a ``TwistStamped`` or (standing in for commands,
as wheel odometry often must) an ``Odometry``; a pose is the pose of an ``Odometry``, ``PoseStamped`` or
``PoseWithCovarianceStamped``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mplog.errors import InputError
from mplog.geometry import FloatArray, se3_from_translation_quaternion

TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
ODOMETRY = "nav_msgs/msg/Odometry"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
POSE_COV_STAMPED = "geometry_msgs/msg/PoseWithCovarianceStamped"
POINTCLOUD2 = "sensor_msgs/msg/PointCloud2"
VELODYNE_SCAN = "velodyne_msgs/msg/VelodyneScan"
LASER_SCAN = "sensor_msgs/msg/LaserScan"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
TF_MESSAGE_ROS1 = "tf/msg/tfMessage"
"""ROS 1's first tf type, laid out as ``tf2_msgs/TFMessage`` is; a ROS 1 ``/tf`` may carry both."""
TF_TYPES = (TF_MESSAGE, TF_MESSAGE_ROS1)

COMMAND_TYPES = (TWIST, TWIST_STAMPED, ODOMETRY)
"""Types ``--cmd-topic`` accepts; only the first two are picked without being asked for."""
POSE_TYPES = (ODOMETRY, POSE_STAMPED, POSE_COV_STAMPED)
SCAN_TYPES_3D = (POINTCLOUD2, VELODYNE_SCAN)
SCAN_TYPES = (*SCAN_TYPES_3D, LASER_SCAN)
"""Lidar types, the 3D ones first: a robot with both a 3D and a planar lidar is odometered on the 3D one."""


def stamp_seconds(stamp: Any) -> float:
    """A ``builtin_interfaces/Time`` (or ROS1 time, which rosbags reads the same way) in seconds."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def message_time(msg: Any, receive_ns: int, clock: str) -> float:
    """When a message was taken: its header stamp on ``clock="header"`` where it has a non-zero one,
    else (and always on ``clock="receive"``) the time the bag received it."""
    header = getattr(msg, "header", None)
    if clock != "receive" and header is not None:
        t = stamp_seconds(header.stamp)
        if t > 0.0:
            return t
    return receive_ns * 1e-9


def command_of(msg: Any, msgtype: str) -> tuple[float, float]:
    """Linear x (m/s) and angular z (rad/s) of a command message of one of ``COMMAND_TYPES``."""
    if msgtype == TWIST:
        twist = msg
    elif msgtype == TWIST_STAMPED:
        twist = msg.twist
    elif msgtype == ODOMETRY:
        twist = msg.twist.twist
    else:
        raise ValueError(f"not a command type: {msgtype}")
    return float(twist.linear.x), float(twist.angular.z)


def _pose_matrix(pose: Any) -> FloatArray:
    p, q = pose.position, pose.orientation
    xyz, quat = np.array([p.x, p.y, p.z]), np.array([q.x, q.y, q.z, q.w])
    if not (np.all(np.isfinite(xyz)) and np.all(np.isfinite(quat)) and np.linalg.norm(quat) > 1e-6):
        raise InputError("a pose with NaN, infinite or all-zero values")
    return se3_from_translation_quaternion(xyz, quat)


def pose_of(msg: Any, msgtype: str) -> FloatArray:
    """The 4 x 4 pose of a message of one of ``POSE_TYPES``."""
    if msgtype == POSE_STAMPED:
        return _pose_matrix(msg.pose)
    if msgtype in (ODOMETRY, POSE_COV_STAMPED):
        return _pose_matrix(msg.pose.pose)
    raise ValueError(f"not a pose type: {msgtype}")


def transforms_of(msg: Any) -> list[tuple[str, str, FloatArray]]:
    """``(parent frame, child frame, parent_T_child)`` for every transform in a message of ``TF_TYPES``."""
    out = []
    for ts in msg.transforms:
        tr, q = ts.transform.translation, ts.transform.rotation
        out.append(
            (
                ts.header.frame_id.lstrip("/"),
                ts.child_frame_id.lstrip("/"),
                se3_from_translation_quaternion([tr.x, tr.y, tr.z], [q.x, q.y, q.z, q.w]),
            )
        )
    return out
