"""A simulated Velodyne VLP-16, so synthesized logs carry the scans a real Jackal's lidar would give.

The model follows the sensor and the ROS velodyne driver closely enough that the scans exercise the same
code paths as real ones (deskewing included):

- 16 lasers fire in the order of their laser ids, at the elevations of Velodyne's VLP-16 calibration
  (``-15, +1, -13, +3 ... +15`` degrees); the ``ring`` field numbers them by elevation, 0 the lowest, as
  velodyne_pointcloud does (so laser id ``i`` is ring ``i // 2 + 8 * (i % 2)``).
- The head spins clockwise seen from above (azimuth 0 along the sensor's +x, REP-103) at 10 Hz; one
  column of 16 firings every azimuth step, each laser 2.304 us after the previous one as in the
  datasheet's 55.296 us firing cycle (scaled to the column period when the step is not 0.2 degrees).
- Every column is cast from the sensor pose at its own firing time (interpolated from the simulator's
  record), and its points are expressed in the sensor frame at that time: a scan taken while moving is
  motion-distorted exactly as a real one is. Within a column the pose is held; the lasers' 35 us stagger
  moves a robot at 2 m/s by 0.07 mm.
- Ranges get Gaussian noise (``range_noise`` 1-sigma, seeded); returns beyond ``max_range`` or closer
  than ``min_range`` are dropped, as the driver drops them (an unorganized cloud, ``is_dense``).
- ``intensity`` is the calibrated reflectivity a VLP-16 reports for diffuse targets (0 to 100):
  ``100 * albedo * cos(incidence)``, rounded, with a fixed albedo per kind of surface (``ALBEDO``), so
  the floor reads darker than the walls and grazing hits fade, and nothing is random.

Points come out as a structured array with the byte layout of the driver's PointCloud2 (``x y z
intensity`` float32, ``ring`` uint16, ``time`` float32 seconds since the scan start; 22 bytes a point).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from mplog.errors import ConfigError
from mplog.geometry import FloatArray
from mplog.world import FLOOR, World

LASER_ELEVATIONS_DEG = np.array([-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15], dtype=float)
"""Elevation of each laser, indexed by laser id (the firing order)."""
RING_OF_LASER = np.argsort(np.argsort(LASER_ELEVATIONS_DEG)).astype(np.uint16)
"""The ``ring`` of each laser id: its rank by elevation, 0 the lowest."""
FIRING_CYCLE = 55.296e-6
"""Seconds of one firing sequence of the 16 lasers (VLP-16 datasheet)."""
LASER_STAGGER = 2.304e-6
"""Seconds between two lasers of a sequence (VLP-16 datasheet)."""

ALBEDO = {"floor": 0.25, "box": 0.45, "cylinder": 0.7, "ramp": 0.35}
"""Diffuse reflectivity by surface kind (walls are boxes): a grey floor, cardboard-like boxes, light posts,
plywood ramps."""

POINT_FIELDS: tuple[tuple[str, str, int], ...] = (
    ("x", "f4", 0),
    ("y", "f4", 4),
    ("z", "f4", 8),
    ("intensity", "f4", 12),
    ("ring", "u2", 16),
    ("time", "f4", 18),
)
"""Name, numpy type and byte offset of each point field, as the velodyne driver lays them out."""
POINT_DTYPE = np.dtype(
    {
        "names": [f[0] for f in POINT_FIELDS],
        "formats": [f"<{f[1]}" for f in POINT_FIELDS],
        "offsets": [f[2] for f in POINT_FIELDS],
        "itemsize": 22,
    }
)

PoseAt = Callable[[FloatArray], FloatArray]
"""Sensor poses in the world, (M, 4, 4), at times (M,) in seconds."""


@dataclass(frozen=True)
class Vlp16:
    """The sensor's settings; ``scan`` fires one revolution."""

    azimuth_step_deg: float = 0.2
    rotation_hz: float = 10.0
    max_range: float = 100.0
    min_range: float = 0.4
    range_noise: float = 0.015
    """1-sigma of the range noise in metres (the datasheet gives +-3 cm typical accuracy)."""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.azimuth_step_deg) and 0.05 <= self.azimuth_step_deg <= 90.0):
            raise ConfigError(f"azimuth step must be between 0.05 and 90 degrees, got {self.azimuth_step_deg}")
        if not (np.isfinite(self.rotation_hz) and self.rotation_hz > 0):
            raise ConfigError(f"lidar rotation rate must be positive, got {self.rotation_hz} Hz")
        if not (0.0 <= self.min_range < self.max_range < np.inf):
            raise ConfigError(f"lidar ranges need 0 <= min < max, got {self.min_range} and {self.max_range}")
        if not (np.isfinite(self.range_noise) and self.range_noise >= 0):
            raise ConfigError(f"lidar range noise must be zero or positive, got {self.range_noise}")

    @property
    def period(self) -> float:
        """Seconds of one revolution (one scan)."""
        return 1.0 / self.rotation_hz

    @property
    def columns(self) -> int:
        """Firing columns in one revolution."""
        return int(np.ceil(360.0 / self.azimuth_step_deg - 1e-9))

    @property
    def column_period(self) -> float:
        return self.period * self.azimuth_step_deg / 360.0

    def firing_times(self) -> FloatArray:
        """Seconds since the scan start of every firing, (columns, 16) by column and laser id."""
        stagger = np.arange(16) * (LASER_STAGGER / FIRING_CYCLE)
        return (np.arange(self.columns)[:, None] + stagger[None, :]) * self.column_period

    @cached_property
    def _beams(self) -> tuple[FloatArray, FloatArray, NDArray[np.uint16]]:
        """Firing times (columns, 16), unit beam directions in the sensor frame (columns, 16, 3) and rings."""
        times = self.firing_times()
        azimuth = -2.0 * np.pi * self.rotation_hz * times  # clockwise
        elevation = np.broadcast_to(np.deg2rad(LASER_ELEVATIONS_DEG), times.shape)
        local = np.stack(
            [np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)], axis=-1
        )
        return times, local, np.tile(RING_OF_LASER, times.shape[0])

    def scan(self, world: World, sensor_pose_at: PoseAt, t_start: float, rng: np.random.Generator) -> NDArray:
        """One revolution starting at ``t_start``: points (POINT_DTYPE) in firing order, in the sensor frame
        at each firing."""
        times, local, rings = self._beams
        poses = sensor_pose_at(t_start + times[:, 0])
        directions = np.matmul(local, np.swapaxes(poses[:, :3, :3], 1, 2)).reshape(-1, 3)
        origins = np.repeat(poses[:, :3, 3], 16, axis=0)
        hits = world.ray_hits(origins, directions, self.max_range)
        keep = np.flatnonzero(np.isfinite(hits.range) & (hits.range >= self.min_range))
        ranges = hits.range[keep] + rng.normal(0.0, self.range_noise, keep.shape[0])
        points = np.empty(keep.shape[0], dtype=POINT_DTYPE)
        xyz = local.reshape(-1, 3)[keep] * ranges[:, None]
        points["x"], points["y"], points["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
        cos_incidence = np.abs(np.sum(directions[keep] * hits.normal[keep], axis=1))
        points["intensity"] = np.rint(100.0 * self._albedo(world, hits.surface[keep]) * cos_incidence)
        points["ring"] = rings[keep]
        points["time"] = times.reshape(-1)[keep]
        return points

    @staticmethod
    def _albedo(world: World, surface: NDArray[np.int64]) -> FloatArray:
        first_cylinder = 1 + len(world.boxes)
        return np.select(
            [surface == FLOOR, surface < first_cylinder, surface < world.first_ramp],
            [ALBEDO["floor"], ALBEDO["box"], ALBEDO["cylinder"]],
            default=ALBEDO["ramp"],
        )
