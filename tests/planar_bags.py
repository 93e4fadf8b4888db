"""Small planar-lidar bags of a known drive, for the planar odometry's and the topic choice's tests.

A differential robot drives a fixed route (straight, a turn on the spot, an arc, straight) through a walled
room with three boxes; a 2D lidar on it, mounted backwards behind the axle as a Neato's is, is ray cast beam
by beam while the robot moves (each beam at its own time, as a spinning lidar takes it). The bag holds
``/scan`` (LaserScan), ``/odom`` (the true motion, or a slipping wheel's), ``/cmd_vel`` and the mounting on
``/tf_static``, on ``/tf`` only, or nowhere; varied by beams, rate, reach, storage and tf.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mplog.geometry import se2_compose, se2_to_se3
from mplog.io.bag_writer import BagWriter
from mplog.timeseries import Trajectory

MOUNT = np.array([-0.08, 0.0, np.pi])
"""base_link -> laser (x, y, yaw): behind the axle, facing backwards."""
WALLS = np.array(
    [
        [-2.0, -2.5, 6.0, -2.5],
        [6.0, -2.5, 6.0, 3.5],
        [6.0, 3.5, -2.0, 3.5],
        [-2.0, 3.5, -2.0, -2.5],
        *[
            edge
            for x0, y0, x1, y1 in ((1.0, 1.2, 1.6, 1.8), (3.5, -1.6, 4.1, -0.9), (-1.2, 0.6, -0.8, 1.4))
            for edge in ((x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0))
        ],
    ]
)
"""Segments x0 y0 x1 y1: the room's walls and three boxes."""
ROUTE = ((0.3, 0.0, 5.0), (0.0, 0.6, 2.6), (0.25, 0.3, 4.0), (0.3, 0.0, 4.0), (0.0, -0.6, 2.6), (0.2, 0.0, 3.0))
"""Commands (v m/s, w rad/s, seconds): straight, a turn on the spot, an arc, straight, a turn back, straight."""


@dataclass(frozen=True)
class PlanarLog:
    beams: int = 360
    rate: float = 10.0
    reach: float = 8.0
    tf: str = "static"
    """``static`` (/tf_static), ``tf`` (/tf only, repeated), ``none``."""
    wheel_scale: float = 1.0
    """The odometry's distance over the true one (above 1: a slipping wheel)."""
    seed: int = 0


def truth(dt: float = 0.01) -> Trajectory:
    """The robot's true base trajectory along ``ROUTE``."""
    t, poses = [0.0], [np.zeros(3)]
    for v, w, seconds in ROUTE:
        for _ in range(round(seconds / dt)):
            poses.append(se2_compose(poses[-1], np.array([v * dt, 0.0, w * dt])))
            t.append(t[-1] + dt)
    return Trajectory(np.array(t), np.array(poses))


def cast(origins: np.ndarray, angles: np.ndarray, reach: float) -> np.ndarray:
    """Ranges from ``origins`` (B, 2) along world ``angles`` (B,) to the nearest segment, inf beyond ``reach``."""
    d = np.stack([np.cos(angles), np.sin(angles)], axis=-1)[:, None, :]
    a, b = WALLS[None, :, :2], WALLS[None, :, 2:]
    e = b - a
    denom = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]
    w = a - origins[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (w[..., 0] * e[..., 1] - w[..., 1] * e[..., 0]) / denom
        u = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / denom
    hit = (s > 0) & (u >= 0) & (u <= 1) & np.isfinite(s)
    r = np.where(hit, s, np.inf).min(axis=1)
    return np.where(r <= reach, r, np.inf)


def write_planar_log(path: Path, log: PlanarLog) -> Trajectory:
    """Write the bag (its format from the suffix); the true base trajectory it shows."""
    rng = np.random.default_rng(log.seed)
    route = truth()
    period, increment = 1.0 / log.rate, 2.0 * np.pi / log.beams
    with BagWriter(path) as bag:
        m = bag.messages
        bag.add_topic("/scan", "sensor_msgs/msg/LaserScan")
        bag.add_topic("/odom", "nav_msgs/msg/Odometry")
        bag.add_topic("/cmd_vel", "geometry_msgs/msg/Twist")
        mount = m.transform_stamped(0, "base_link", "laser", se2_to_se3(MOUNT))
        if log.tf == "static":
            bag.add_topic("/tf_static", "tf2_msgs/msg/TFMessage", latched=True)
            bag.write("/tf_static", 1, m.tf_message([mount]))
        elif log.tf == "tf":
            bag.add_topic("/tf", "tf2_msgs/msg/TFMessage")
        start = 0.0
        for v, w, seconds in ROUTE:
            for k in range(round(seconds * 10)):
                bag.write("/cmd_vel", round((start + 0.1 * k) * 1e9) + 2, m.twist(v, w))
            start += seconds
        for t in np.arange(0.0, route.t[-1] - 0.05, 0.05):
            pose = route.interpolate(np.array([t]))[0]
            odom = np.array([pose[0] * log.wheel_scale, pose[1] * log.wheel_scale, pose[2]])
            ns = round(t * 1e9) + 3
            bag.write(
                "/odom", ns, m.odometry(ns, "odom", "base_link", se2_to_se3(odom), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
            )
            if log.tf == "tf":
                bag.write("/tf", ns + 1, m.tf_message([mount]))
        for t0 in np.arange(0.0, route.t[-1] - period, period):
            times = t0 + np.arange(log.beams) * (period / log.beams)
            sensor = se2_compose(route.interpolate(times), MOUNT)
            ranges = cast(sensor[:, :2], sensor[:, 2] + np.arange(log.beams) * increment, log.reach)
            noisy = ranges + rng.normal(0.0, 0.01, ranges.shape)
            ns = round(t0 * 1e9) + 4
            scan = m.laser_scan(ns, "laser", noisy, 0.0, increment, period / log.beams, period, (0.05, log.reach))
            bag.write("/scan", ns, scan)
    return route
