"""The floor under the robot: its height in base_link, found from a scan, and heights above it.

Heights are measured through the nominal sensor mount (not the odometry's tilt, which drifts), so a
return's height above the floor is the same whichever way the odometry thinks the sensor leans. The
floor is the most common height (2 cm bins) among returns well below the sensor and away from the
robot's own body, which on any floor a lidar sees is the floor itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mplog.geometry import FloatArray


@dataclass(frozen=True)
class Ground:
    base_t_sensor: FloatArray
    """base_link -> sensor."""
    floor_z: float
    """Height of the floor in base_link (negative where base_link sits above the floor)."""

    def in_base(self, points: FloatArray) -> FloatArray:
        """Sensor-frame points (N, 3) in base_link."""
        b = self.base_t_sensor
        return np.asarray(points, dtype=float) @ b[:3, :3].T + b[:3, 3]

    def heights(self, points: FloatArray) -> FloatArray:
        """Heights (N,) above the floor of sensor-frame points (N, 3)."""
        b = self.base_t_sensor
        return np.asarray(points, dtype=float) @ b[2, :3] + (b[2, 3] - self.floor_z)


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
