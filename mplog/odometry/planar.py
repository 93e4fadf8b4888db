"""Lidar odometry for planar scans (``sensor_msgs/LaserScan``) of a wheeled robot, with or without wheel odometry.

A 2D lidar on a small robot gives what a 3D lidar does not: sparse scans (20 to 150 valid beams of 360 is
normal indoors), a short reach (3.5 m for a TurtleBot3's LDS, 5 m for a Neato's), and at 5 Hz a sweep long
enough for the robot to turn 10 degrees while taking it. What holds on such scans, as Kinematic-ICP
(Guadagnino et al., 2024) does for wheeled robots:

- a motion prior: the wheel odometry's motion between two scans where the bag has it (``fused``), else the
  last step repeated (lidar only);
- deskewing with the wheel odometry's motion: each beam is moved to the sweep's end by the motion over its
  share of the sweep (without odometry nothing is deskewed: at 5 Hz the last step carries the matcher's own
  error into the next scan, and ``mplog bench real`` measured it worse than leaving the sweep as it is);
- the kinematic constraint of a wheeled base: between two scans it drives along an arc; the matched step is
  projected onto the arc of the same heading change (its sideways part dropped, what a unicycle cannot do),
  before the scan enters the matcher's map.

The scan matching itself comes from a library (``mplog.odometry.scan_matchers``); which one by default
(``DEFAULT_MATCHER``) was decided by ``mplog bench real``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from mplog.geometry import FloatArray, se2_compose, se2_relative, se2_to_se3, se3_to_se2
from mplog.io.pointcloud import Scan
from mplog.odometry.lidar import MAX_SCAN_SPAN, OdometryStats, RegisteredScan
from mplog.odometry.scan_matchers import make_matcher
from mplog.timeseries import Trajectory

MIN_BEAMS = 20
"""Fewer valid beams than this and a planar scan is skipped (and counted): 20 of 360 still pin down a room."""
DEFAULT_MATCHER = {"fused": "kiss-icp", "lidar": "karto"}
"""The matcher with and without a wheel-odometry prior (``mplog bench real`` compares them)."""


@dataclass(frozen=True)
class PlanarConfig:
    matcher: str | None = None
    """``kiss-icp``, ``karto`` or ``small-gicp``; None takes ``DEFAULT_MATCHER``."""
    voxel_size: float = 0.05
    """Metres: a 2D lidar's beams lie centimetres apart on nearby walls; KISS-ICP's 3D default would merge them."""
    max_range: float = 100.0
    min_range: float = 0.05
    deskew: bool = True
    """Deskew with the wheel odometry's motion over the sweep (where there is one and the beams are timed)."""
    kinematic: bool = True
    """Project each step onto the arc a wheeled base can drive."""


def unicycle_step(step: FloatArray) -> FloatArray:
    """The base's step (x, y, yaw in its own frame) moved to the arc of the same heading change: a wheeled base
    that turns by ``yaw`` while driving ends up along the chord at ``yaw / 2``; the part across it is dropped."""
    half = 0.5 * float(step[2])
    chord = float(step[0]) * np.cos(half) + float(step[1]) * np.sin(half)
    return np.array([chord * np.cos(half), chord * np.sin(half), float(step[2])])


def deskew_planar(scan: Scan, sweep: FloatArray) -> FloatArray:
    """The scan's points moved to the sensor frame at its latest point, the sensor having moved by ``sweep``
    (x, y, yaw, from the earliest point to the latest) at a steady rate."""
    if scan.times is None or not scan.times.size or not scan.times.max() > 0.0:
        return scan.points
    back = scan.times / scan.times.max() - 1.0
    angle = back * sweep[2]
    c, s = np.cos(angle), np.sin(angle)
    p = scan.points
    return np.c_[c * p[:, 0] - s * p[:, 1] + back * sweep[0], s * p[:, 0] + c * p[:, 1] + back * sweep[1], p[:, 2]]


class PlanarOdometry:
    """Registers planar scans one at a time. With ``prior`` (the wheel odometry's base trajectory) its motion
    seeds and deskews every scan; without, the last step does. Poses are in the odometry frame of
    ``mplog.odometry.lidar`` (the sensor's frame at the first scan), so the extraction treats both alike."""

    def __init__(self, config: PlanarConfig, base_t_sensor: FloatArray, prior: Trajectory | None = None) -> None:
        self.config = config
        self.prior = prior
        self.mode = "fused" if prior is not None else "lidar"
        self.matcher_name = config.matcher or DEFAULT_MATCHER[self.mode]
        self.matcher = make_matcher(self.matcher_name, config.voxel_size, config.max_range, config.min_range)
        self.stats = OdometryStats()
        self._mount = se3_to_se2(base_t_sensor)
        self._b = np.asarray(base_t_sensor, dtype=float)
        self._b_inv = np.linalg.inv(self._b)
        self._base: FloatArray | None = None
        """The base's pose at the last scan, in the odometry frame (the base at the first scan)."""
        self._t: float | None = None
        self._step = np.zeros(3)
        self._step_seconds = 0.0
        self._points = np.zeros((0, 3))

    def _prior_motion(self, t0: float, t1: float) -> FloatArray:
        """The base's motion (x, y, yaw in its frame at ``t0``) from ``t0`` to ``t1``: the wheel odometry's where
        it covers both, else the last step scaled to the interval."""
        prior = self.prior
        if prior is not None and prior.t[0] <= t0 and t1 <= prior.t[-1]:
            a, b = prior.interpolate(np.array([t0, t1]))
            return se2_relative(a, b)
        if self._step_seconds <= 0.0:
            return np.zeros(3)
        return self._step * ((t1 - t0) / self._step_seconds)

    def _sensor_motion(self, base_motion: FloatArray) -> FloatArray:
        """The sensor's motion in its own frame for a base motion in the base's frame."""
        return se2_relative(self._mount, se2_compose(base_motion, self._mount))

    def register(self, scan: Scan, ground: object = None) -> RegisteredScan | None:
        """The sensor pose at the scan's latest point, or None if the scan has fewer than ``MIN_BEAMS`` beams."""
        in_range = np.hypot(scan.points[:, 0], scan.points[:, 1]) if len(scan) else np.zeros(0)
        keep = (in_range >= self.config.min_range) & (in_range <= self.config.max_range)
        if np.count_nonzero(keep) < MIN_BEAMS:
            self.stats.too_few_points += 1
            return None
        timed = scan.times is not None and 0.0 < float(scan.times.max()) <= MAX_SCAN_SPAN
        if scan.times is None:
            self.stats.no_time_field += 1
        elif not timed:
            self.stats.equal_times += 1
        t = scan.end if timed else scan.stamp
        points = scan.points
        deskew = self.config.deskew and timed and self.prior is not None
        if deskew:
            points = deskew_planar(scan, self._sensor_motion(self._prior_motion(scan.start, scan.end)))
            self.stats.deskewed += 1
        points = points[keep]
        start = time.perf_counter()
        if self._base is None or self._t is None:
            base = np.zeros(3)
        else:
            guess = se2_compose(self._base, self._prior_motion(self._t, t))
            sensor = self.matcher.match(points, scan.beams, se2_compose(guess, self._mount))
            base = se2_compose(sensor, se2_relative(self._mount, np.zeros(3)))
            if self.config.kinematic:
                base = se2_compose(self._base, unicycle_step(se2_relative(self._base, base)))
            self._step, self._step_seconds = se2_relative(self._base, base), t - self._t
        self.matcher.add(points, scan.beams, se2_compose(base, self._mount))
        self.stats.register_seconds += time.perf_counter() - start
        self.stats.scans += 1
        self._base, self._t, self._points = base, t, points
        pose = self._b_inv @ se2_to_se3(base) @ self._b
        return RegisteredScan(t, pose, deskew)

    def deskewed(self, scan: Scan) -> FloatArray:
        """The last registered scan's points in the sensor frame at its pose time, for the map."""
        return self._points
