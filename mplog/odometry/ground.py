"""The ground under and around the robot: the floor height it started on, and the level ground in each scan.

Heights are measured through the nominal sensor mount (not the odometry's tilt, which drifts), so a
return's height above the floor is the same whichever way the odometry thinks the sensor leans. The
floor at the start is the most common height (2 cm bins) among returns well below the sensor and away
from the robot's own body, which on any floor a lidar sees is the floor itself.

Ground following. The map's level is the floor the robot started on. After each scan is registered,
``level_plane`` looks for that floor in it (or any ground at its height and attitude: the yard around a
ramp): starting from where the registered pose says the level floor lies in base_link, it gathers the
low returns near that plane (a gate that widens with range, for the tilt the pose may be off by), fits a
plane to them by least squares and refits twice on tighter gates around the fit, which leaves out the
feet of ramps and a ramp's level top (its height is another). ``on_level_ground`` then turns and
lifts the base so that this plane is level and at the floor's height, keeping the odometry's x, y and
heading (yaw): on a ramp the base keeps the ramp's pitch and roll (seen against the level ground around it)
instead of being pressed flat. Where no such ground is in view (too few returns, all along a line),
the odometry's pose is kept as it is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from mplog.geometry import FloatArray

MIN_LEVEL_RETURNS = 200
"""Fewer inliers than this and a scan's level plane is not trusted."""
LEVEL_GATES = ((0.05, 0.01), (0.03, 0.003), (0.03, 0.003))
"""Metres, and metres per metre of range: how far a return may lie from the plane to be taken for it, for
the first fit (around the prediction: 0.01 m/m is about 0.6 degrees of tilt) and the refits around it."""


@dataclass(frozen=True)
class Ground:
    base_t_sensor: FloatArray
    """base_link -> sensor."""
    floor_z: float
    """Height of the floor in base_link at the start (negative where base_link sits above the floor)."""

    def in_base(self, points: FloatArray) -> FloatArray:
        """Sensor-frame points (N, 3) in base_link."""
        b = self.base_t_sensor
        return np.asarray(points, dtype=float) @ b[:3, :3].T + b[:3, 3]


@dataclass(frozen=True)
class Plane:
    """Points p of the plane satisfy ``normal . p = offset`` (base_link; the unit normal points up)."""

    normal: FloatArray
    offset: float
    inliers: int

    def heights(self, points: FloatArray) -> FloatArray:
        """Heights (N,) above the plane of points (N, 3) in base_link."""
        return points @ self.normal - self.offset


def estimate_ground(points: FloatArray, base_t_sensor: FloatArray, max_distance: float = 15.0) -> Ground:
    """The floor seen in one scan (sensor-frame points); base_link's own height where too few returns fall low."""
    base_t_sensor = np.asarray(base_t_sensor, dtype=float)
    ground = Ground(base_t_sensor, 0.0)
    pts = ground.in_base(points)
    sensor = base_t_sensor[:3, 3]
    horizontal = np.hypot(pts[:, 0] - sensor[0], pts[:, 1] - sensor[1])
    low = pts[(pts[:, 2] < sensor[2] - 0.1) & (horizontal > 0.5) & (horizontal < max_distance), 2]
    if low.size < 50:
        return ground
    counts, edges = np.histogram(low, bins=np.arange(low.min(), low.max() + 0.04, 0.02))
    i = int(np.argmax(counts))
    return Ground(base_t_sensor, float(np.median(low[(low >= edges[i]) & (low <= edges[i + 1])])))


def level_in_base(base_pose: FloatArray, floor_z: float) -> Plane:
    """Where the map's level floor lies in base_link when the base is at ``base_pose`` (4 x 4, map frame)."""
    normal = base_pose[:3, :3].T @ np.array([0.0, 0.0, 1.0])
    return Plane(normal, float(floor_z - base_pose[2, 3]), 0)


def level_plane(
    points_base: FloatArray, sensor_xy: FloatArray, predicted: Plane, max_range: float = 20.0
) -> Plane | None:
    """The level ground in one scan (points in base_link) near where ``predicted`` puts it; None where too few
    returns support a plane or they lie along a line."""
    rel = points_base[:, :2] - sensor_xy
    reach = np.hypot(rel[:, 0], rel[:, 1])
    near = (reach > 1.0) & (reach < max_range)
    pts, reach = points_base[near], reach[near]
    plane = predicted
    for base, per_metre in LEVEL_GATES:
        inside = np.abs(plane.heights(pts)) < base + per_metre * reach
        if np.count_nonzero(inside) < MIN_LEVEL_RETURNS:
            return None
        fitted = _fit_plane(pts[inside])
        if fitted is None:
            return None
        plane = fitted
    return plane


def _fit_plane(points: FloatArray) -> Plane | None:
    """Least-squares plane (orthogonal distances) through points (N, 3); None where they lie along a line."""
    centre = points.mean(axis=0)
    spread, axes = np.linalg.eigh(np.cov((points - centre).T))
    if spread[1] < 0.25:  # the second-widest extent under half a metre (1-sigma): a line, not a plane
        return None
    normal = axes[:, 0] if axes[2, 0] > 0 else -axes[:, 0]
    return Plane(normal, float(normal @ centre), len(points))


def on_level_ground(base_pose: FloatArray, plane: Plane, floor_z: float) -> FloatArray:
    """``base_pose`` (4 x 4, map frame) tilted and lifted so that ``plane`` (seen from the base) is level and at
    the start floor's height; x, y and the heading (yaw of the ZYX angles) kept."""
    n = plane.normal  # the map's up, seen from the base: (-sin pitch, sin roll cos pitch, cos roll cos pitch)
    pitch = float(np.arcsin(np.clip(-n[0], -1.0, 1.0)))
    roll = float(np.arctan2(n[1], n[2]))
    yaw = float(np.arctan2(base_pose[1, 0], base_pose[0, 0]))
    out = np.eye(4)
    out[:3, :3] = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
    out[:2, 3] = base_pose[:2, 3]
    out[2, 3] = floor_z - plane.offset
    return out
