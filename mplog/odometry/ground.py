"""The ground under and around the robot: the floor height it started on, and the level ground in each scan.

Heights are measured through the nominal sensor mount (not the odometry's tilt, which drifts), so a
return's height above the floor is the same whichever way the odometry thinks the sensor leans. The
floor at the start is the most common height (2 cm bins) among returns well below the sensor and away
from the robot's own body, which on any floor a lidar sees is the floor itself.

Ground following. The map's level is the floor the robot started on. In every scan ``level_plane``
looks for that floor (or any ground at its height and attitude: a yard beside a ramp, a landing):
starting from where the odometry's pose says the level floor should lie in base_link, it gathers the
low returns near that plane (a gate that widens with range, for the tilt the pose may be off by), fits a
plane to them by least squares and refits on the closer inliers. ``on_level_ground`` then turns and
lifts the base so that this plane is level and at the floor's height, keeping the odometry's x, y and
heading: on a ramp the base keeps the ramp's pitch and roll (seen against the level ground around it)
instead of being pressed flat. Where no such ground is in view (too few returns, all along a line),
the odometry's pose is kept as it is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mplog.geometry import FloatArray

MIN_LEVEL_RETURNS = 200
"""Fewer inliers than this and a scan's level plane is not trusted."""
LEVEL_GATE = (0.05, 0.02)
"""Metres, and metres per metre of range: how far a return may lie from the predicted level plane to be
taken for it (0.02 m/m is about a degree of tilt error)."""
LEVEL_REFIT_GATE = (0.04, 0.004)
"""The same for the second fit, around the first."""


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
    for base, per_metre in (LEVEL_GATE, LEVEL_REFIT_GATE):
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
    """``base_pose`` (4 x 4, map frame) turned and lifted so that ``plane`` (seen from the base) is level and
    at the start floor's height; x, y kept, and the heading but for the second-order change of the tilt."""
    rotation = base_pose[:3, :3]
    seen = rotation @ plane.normal
    axis = np.cross(seen, [0.0, 0.0, 1.0])
    sin = float(np.linalg.norm(axis))
    cos = float(seen[2])
    if sin > 1e-12:
        k = axis / sin
        cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        rotation = (np.eye(3) + sin * cross + (1.0 - cos) * cross @ cross) @ rotation
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:2, 3] = base_pose[:2, 3]
    out[2, 3] = floor_z - plane.offset
    return out
