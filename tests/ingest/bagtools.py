"""Test helpers that write small, deliberately odd bags with rosbags directly (malformed-input tests).

Normal test bags come from ``mplog synth``; these helpers exist to make what synth never would: NaN
points, one shared point time, stamps going backwards, a single scan, odd time-field spellings.
Scans are ray cast in the built-in lab world from a coarse 16-ring pattern with the robot standing
still during each sweep.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.typesys import Stores, get_typestore

from mplog.world import World

STORE = get_typestore(Stores.ROS2_HUMBLE)
T = STORE.types
SENSOR_HEIGHT = 0.4  # above the floor, with base_link on the floor


@dataclass
class Message:
    topic: str
    msgtype: str
    t: float
    msg: Any


def stamp(t: float) -> Any:
    ns = round(t * 1e9)
    return T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def header(t: float, frame: str = "") -> Any:
    return T["std_msgs/msg/Header"](stamp=stamp(t), frame_id=frame)


def twist(v: float, w: float) -> Any:
    vec = T["geometry_msgs/msg/Vector3"]
    return T["geometry_msgs/msg/Twist"](linear=vec(x=v, y=0.0, z=0.0), angular=vec(x=0.0, y=0.0, z=w))


def odometry(t: float, x: float, y: float, yaw: float, v: float = 0.0, w: float = 0.0) -> Any:
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
        orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=np.sin(yaw / 2), w=np.cos(yaw / 2)),
    )
    cov = np.zeros(36)
    return T["nav_msgs/msg/Odometry"](
        header=header(t, "odom"),
        child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=cov),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist(v, w), covariance=cov),
    )


def tf_static(parent: str, child: str, xyz: Sequence[float]) -> Any:
    tr = T["geometry_msgs/msg/Transform"](
        translation=T["geometry_msgs/msg/Vector3"](x=xyz[0], y=xyz[1], z=xyz[2]),
        rotation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
    )
    ts = T["geometry_msgs/msg/TransformStamped"](header=header(0.0, parent), child_frame_id=child, transform=tr)
    return T["tf2_msgs/msg/TFMessage"](transforms=[ts])


def lab_scan(pose_at: Callable[[float], np.ndarray], t: float, columns: int = 360, rings: int = 16):
    """Points (N, 3) in the sensor frame at each column's firing time, and those times (N,) from ``t``.

    ``pose_at(time)`` gives the sensor's planar pose; each column is fired from the pose at its time,
    so a moving sensor's scan is distorted as a real one is.
    """
    world = World.load("lab")
    times = np.arange(columns) * (0.1 / columns)
    poses = np.stack([pose_at(t + tc) for tc in times])  # (C, 3)
    az = np.linspace(0.0, 2 * np.pi, columns, endpoint=False)
    el = np.radians(np.linspace(-15.0, 15.0, rings))
    a, e = np.meshgrid(az, el, indexing="ij")  # (C, R)
    d_sensor = np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=-1)  # (C, R, 3)
    heading = (poses[:, 2] + 0 * a.T).T  # (C, R)
    c, s = np.cos(heading), np.sin(heading)
    d_world = np.stack(
        [c * d_sensor[..., 0] - s * d_sensor[..., 1], s * d_sensor[..., 0] + c * d_sensor[..., 1], d_sensor[..., 2]],
        axis=-1,
    )
    origins = np.repeat(np.c_[poses[:, :2], np.full(columns, SENSOR_HEIGHT)], rings, axis=0)
    ranges = world.ray_cast(origins, d_world.reshape(-1, 3), 30.0)
    keep = np.isfinite(ranges)
    points = d_sensor.reshape(-1, 3)[keep] * ranges[keep, None]
    return points, np.repeat(times, rings)[keep]


def pointcloud(t: float, xyz: np.ndarray, fields: dict[str, np.ndarray], frame: str = "velodyne") -> Any:
    """A PointCloud2 holding float32 x y z and the extra fields given (their dtypes as given)."""
    dtype_codes = {"i1": 1, "u1": 2, "i2": 3, "u2": 4, "i4": 5, "u4": 6, "f4": 7, "f8": 8}
    columns: dict[str, np.ndarray] = {
        "x": xyz[:, 0].astype(np.float32),
        "y": xyz[:, 1].astype(np.float32),
        "z": xyz[:, 2].astype(np.float32),
        **fields,
    }
    record = np.dtype([(name, col.dtype.newbyteorder("<")) for name, col in columns.items()])
    data = np.zeros(xyz.shape[0], dtype=record)
    for name, col in columns.items():
        data[name] = col
    point_fields = [
        T["sensor_msgs/msg/PointField"](
            name=name, offset=record.fields[name][1], datatype=dtype_codes[record[name].str[1:]], count=1
        )
        for name in columns
    ]
    return T["sensor_msgs/msg/PointCloud2"](
        header=header(t, frame),
        height=1,
        width=xyz.shape[0],
        fields=point_fields,
        is_bigendian=False,
        point_step=record.itemsize,
        row_step=record.itemsize * xyz.shape[0],
        data=np.frombuffer(data.tobytes(), dtype=np.uint8),
        is_dense=False,
    )


def arc(v: float = 0.3, w: float = 0.0, start: Sequence[float] = (0.0, 0.0, 0.0)) -> Callable[[float], np.ndarray]:
    """The planar pose at time t of driving at a constant (v, w) from ``start`` at t = 0."""
    x, y, yaw = start

    def pose_at(t: float) -> np.ndarray:
        if abs(w) > 1e-9:
            px = x + v / w * (np.sin(yaw + w * t) - np.sin(yaw))
            py = y - v / w * (np.cos(yaw + w * t) - np.cos(yaw))
        else:
            px, py = x + v * t * np.cos(yaw), y + v * t * np.sin(yaw)
        return np.array([px, py, yaw + w * t])

    return pose_at


def scan_messages(
    pose_at: Callable[[float], np.ndarray], duration: float, t0: float = 100.0, columns: int = 360
) -> list[Message]:
    """10 Hz PointCloud2 messages (``time`` float32 field, stamped at the sweep start) over ``duration``."""
    out = []
    for k in range(round(duration * 10)):
        t = 0.1 * k
        xyz, times = lab_scan(pose_at, t, columns)
        msg = pointcloud(t0 + t, xyz, {"time": times.astype(np.float32)})
        out.append(Message("/velodyne_points", "sensor_msgs/msg/PointCloud2", t0 + t, msg))
    return out


def command_messages(v: float, w: float, duration: float, t0: float = 100.0, rate: float = 20.0) -> list[Message]:
    return [
        Message("/cmd_vel", "geometry_msgs/msg/Twist", t0 + k / rate, twist(v, w)) for k in range(int(duration * rate))
    ]


def write_bag(path: Path, messages: Sequence[Message], storage: str = "mcap") -> Path:
    """Write a rosbag2 bag folder, ``mcap`` or ``sqlite3``."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9 if storage == "mcap" else 8, storage_plugin=plugin) as writer:
        conns = {}
        for m in messages:
            if m.topic not in conns:
                conns[m.topic] = writer.add_connection(m.topic, m.msgtype, typestore=STORE)
            writer.write(conns[m.topic], round(m.t * 1e9), STORE.serialize_cdr(m.msg, m.msgtype))
    return path


def file_state(path: Path) -> dict[str, tuple[int, int, str]]:
    """Size, mtime and content hash of every file under ``path`` (to prove an input was left untouched)."""
    import hashlib

    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    return {str(p): (p.stat().st_size, p.stat().st_mtime_ns, hashlib.sha256(p.read_bytes()).hexdigest()) for p in files}
