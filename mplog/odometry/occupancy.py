"""An occupancy grid from registered scans, built as they arrive (memory grows with the area, not the log).

Scans are placed with the planar base pose and the nominal extrinsic (not the full odometry pose,
whose tilt drifts), so heights are measured from the floor (``odometry.ground``).

- A return between ``min_height`` and ``max_height`` above the floor is an obstacle hit.
- Off a level floor (given the base's full pose from odometry that follows the ground): a return within
  ``min_height`` of ground the robot can drive (``odometry.ground.DrivableGround``: a ramp's surface, the
  floor seen from a ramp) is ground, not an obstacle, so a ramp is free; a ramp's open side, a box or a
  wall stand above the drivable ground and stay obstacles.
- Free space is traced along the beams that reached the floor: around the sensor, an azimuth bin is
  free out to its farthest floor return (nothing stood in that beam's way), but never past the
  nearest obstacle hit in the bin, and at most ``free_range``. Beams that end on an obstacle or above
  the band free nothing, since a beam passing over a low box proves nothing below it. Bins no beam
  fell in take the smaller reach of their nearest neighbours within ``max_gap``, so a scan coarser than
  the bins still frees the space between its beams.
- A planar lidar's returns (``planar``) all lie in one plane: each is an obstacle hit, and its beam
  frees the space before it.
- A scan is added when the robot has moved ``keyframe_distance`` or turned ``keyframe_angle`` since
  the last one added, so standing still does not count the same view many times.
- A cell is occupied where hits make up at least ``occupied_ratio`` of its observations (hits plus
  times seen free), free where it was seen and is not occupied, unknown where it was never seen.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mplog.geometry import FloatArray, se2_relative, se2_transform_points
from mplog.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from mplog.odometry.ground import DrivableGround, Ground
from mplog.terrain import MAX_SLOPE_DEG, MAX_STEP


@dataclass(frozen=True)
class MapConfig:
    resolution: float = 0.05
    """Metres per cell."""
    min_height: float = 0.10
    """Metres above the floor from which a return is an obstacle (lower ones are floor)."""
    max_height: float = 1.5
    """Metres above the floor up to which a return is an obstacle."""
    free_range: float = 15.0
    """Metres; free space is traced no farther from the sensor than this."""
    max_gap: float = np.radians(1.5)
    """Radians; empty azimuth bins up to this far from a filled one on each side take the smaller reach."""
    max_slope_deg: float = MAX_SLOPE_DEG
    """Degrees: the steepest ground the robot drives (drivable ground; the ground-truth grid's default)."""
    max_step: float = MAX_STEP
    """Metres: the highest step the robot drives over (drivable ground; the ground-truth grid's default)."""
    keyframe_distance: float = 0.25
    keyframe_angle: float = np.radians(10.0)
    occupied_ratio: float = 0.3


_GROW_MARGIN = 5.0
"""Metres added around the grid whenever a scan reaches beyond it (fewer reallocations)."""


class OccupancyMapper:
    def __init__(self, ground: Ground, config: MapConfig | None = None, planar: bool = False) -> None:
        self.config = config or MapConfig()
        self.planar = planar
        self.ground = ground
        self._b = ground.base_t_sensor
        self.keyframes = 0
        self._last: FloatArray | None = None
        self._origin = np.zeros(2)  # map-frame corner of cell (0, 0), a multiple of the resolution
        self._hits = np.zeros((0, 0), dtype=np.int32)
        self._free = np.zeros((0, 0), dtype=np.int32)
        n_bins = int(np.ceil(2.0 * np.pi * self.config.free_range / self.config.resolution))
        self._bins = max(n_bins, 360)
        centres = (np.arange(self._bins) + 0.5) * (2.0 * np.pi / self._bins) - np.pi
        self._bin_directions = np.stack([np.cos(centres), np.sin(centres)], axis=-1)
        self.drivable: DrivableGround | None = None
        """The ground the robot can drive, once scans come with the base's full pose."""

    def _bin_of(self, dx: FloatArray, dy: FloatArray) -> np.ndarray:
        """Azimuth bin of directions (dx, dy) seen from the sensor."""
        scaled = (np.arctan2(dy, dx) + np.pi) * (self._bins / (2.0 * np.pi))
        return scaled.astype(np.int64) % self._bins

    def wants(self, base_pose: FloatArray) -> bool:
        """Whether a scan taken at planar base pose (3,) would add a new view."""
        if self._last is None:
            return True
        rel = se2_relative(self._last, base_pose)
        moved = np.hypot(rel[0], rel[1]) >= self.config.keyframe_distance
        return bool(moved or abs(rel[2]) >= self.config.keyframe_angle)

    def add(self, base_pose: FloatArray, points: FloatArray, base_se3: FloatArray | None = None) -> None:
        """Add a scan: points (N, 3) in the sensor frame, taken with the base at planar pose (3,); with
        ``base_se3``, the base's full pose (4 x 4, from odometry that follows the ground), returns on drivable
        ground are measured from it."""
        cfg = self.config
        self._last = np.asarray(base_pose, dtype=float)
        self.keyframes += 1
        pts = self.ground.in_base(points)
        if pts.shape[0] == 0:
            return
        if self.planar:
            obstacle = floor = np.ones(pts.shape[0], dtype=bool)  # each beam frees up to its return
        else:
            height = pts[:, 2] - self.ground.floor_z
            obstacle = (height >= cfg.min_height) & (height <= cfg.max_height)
            floor = height < cfg.min_height
            if base_se3 is not None:
                # Only ever from obstacle to ground: the full pose's tilt is good enough to tell a ramp from a
                # box, not to move a floor return's height by the last few centimetres.
                ground = self._on_drivable(np.asarray(base_se3, dtype=float), pts)
                obstacle &= ~ground
                floor |= ground
        xy = se2_transform_points(self._last, pts[:, :2])
        sensor = se2_transform_points(self._last, self._b[None, :2, 3])[0]

        rel = xy - sensor
        rng = np.hypot(rel[:, 0], rel[:, 1])
        bins = self._bin_of(rel[:, 0], rel[:, 1])
        nearest = np.full(self._bins, np.inf)
        np.minimum.at(nearest, bins[obstacle], rng[obstacle])
        reach = np.zeros(self._bins)
        np.maximum.at(reach, bins[floor], rng[floor])
        reach = np.clip(np.minimum(reach, nearest - cfg.resolution), 0.0, cfg.free_range)
        filled = np.zeros(self._bins, dtype=bool)
        filled[bins] = True
        reach = self._fill_gaps(reach, filled)

        # The free region is the star polygon of the bins' reaches; only its bounding box is rasterised.
        ends = sensor + reach[:, None] * self._bin_directions
        hit_xy = xy[obstacle]
        lo, hi = np.minimum(ends.min(axis=0), sensor), np.maximum(ends.max(axis=0), sensor)
        if hit_xy.size:
            lo, hi = np.minimum(lo, hit_xy.min(axis=0)), np.maximum(hi, hit_xy.max(axis=0))
        self._cover(lo, hi)

        res = cfg.resolution
        if reach.max() > 0.0:
            c0 = np.floor((ends.min(axis=0) - self._origin) / res).astype(np.int64)
            c1 = np.floor((ends.max(axis=0) - self._origin) / res).astype(np.int64) + 1
            cols = np.arange(c0[0], c1[0])
            rows = np.arange(c0[1], c1[1])
            dx = (self._origin[0] + (cols + 0.5) * res - sensor[0])[None, :]
            dy = (self._origin[1] + (rows + 0.5) * res - sensor[1])[:, None]
            seen = np.hypot(dx, dy) < reach[self._bin_of(dx, dy)]
            self._free[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1] += seen
        if hit_xy.size:
            cells = ((hit_xy - self._origin) * (1.0 / res)).astype(np.int64)
            # Fancy-index increments do not accumulate repeats: each cell counts once per scan.
            self._hits.flat[cells[:, 1] * self._hits.shape[1] + cells[:, 0]] += 1

    def _on_drivable(self, base_se3: FloatArray, pts: FloatArray) -> np.ndarray:
        """Which returns (``pts`` in base_link) lie within ``min_height`` of the drivable ground under them;
        the scan is added to the drivable ground first."""
        if self.drivable is None:
            cfg = self.config
            self.drivable = DrivableGround(self.ground.base_t_sensor[2, 3], cfg.max_slope_deg, cfg.max_step)
        self.drivable.add(base_se3, pts, self.ground.floor_z)
        world = pts @ base_se3[:3, :3].T + base_se3[:3, 3]
        with np.errstate(invalid="ignore"):
            return np.abs(world[:, 2] - self.drivable.heights_at(world[:, :2])) < self.config.min_height

    def _fill_gaps(self, reach: FloatArray, filled: np.ndarray) -> FloatArray:
        """Reach of empty bins: the smaller of the nearest filled bins' on both sides, if both are near."""
        if filled.all() or not filled.any():
            return reach
        n = self._bins
        idx = np.arange(n)
        tiled = np.concatenate([filled, filled, filled])  # wrap around the circle
        marks = np.where(tiled, np.arange(3 * n), -1)
        before = np.maximum.accumulate(marks)[n : 2 * n]
        marks = np.where(tiled, np.arange(3 * n), 4 * n)
        after = np.minimum.accumulate(marks[::-1])[::-1][n : 2 * n]
        limit = self.config.max_gap * n / (2.0 * np.pi)
        near = ~filled & (idx + n - before <= limit) & (after - idx - n <= limit)
        out = reach.copy()
        out[near] = np.minimum(reach[before[near] % n], reach[after[near] % n])
        return out

    def _cover(self, lo: FloatArray, hi: FloatArray) -> None:
        """Grow the count arrays so the map-frame box [lo, hi] lies on them."""
        res = self.config.resolution
        rows, cols = self._hits.shape
        x1, y1 = self._origin + np.array([cols, rows]) * res
        if rows and lo[0] >= self._origin[0] and lo[1] >= self._origin[1] and hi[0] < x1 and hi[1] < y1:
            return
        if rows:
            lo = np.minimum(lo, self._origin)
            hi = np.maximum(hi, [x1, y1])
        new_origin = np.floor((lo - _GROW_MARGIN) / res) * res
        new_size = np.ceil((hi + _GROW_MARGIN - new_origin) / res).astype(np.int64)
        hits = np.zeros((new_size[1], new_size[0]), dtype=np.int32)
        free = np.zeros_like(hits)
        if rows:
            off = np.round((self._origin - new_origin) / res).astype(np.int64)
            hits[off[1] : off[1] + rows, off[0] : off[0] + cols] = self._hits
            free[off[1] : off[1] + rows, off[0] : off[0] + cols] = self._free
        self._origin, self._hits, self._free = new_origin, hits, free

    def grid(self) -> OccupancyGrid:
        """The map so far, cropped to the cells ever seen (with a one-cell unknown border)."""
        res = self.config.resolution
        hits, free = self._hits, self._free
        seen = (hits + free) > 0
        if not seen.any():
            return OccupancyGrid(
                np.full((1, 1), UNKNOWN, dtype=np.int8), res, (float(self._origin[0]), float(self._origin[1]))
            )
        occupied = (hits > 0) & (hits >= self.config.occupied_ratio * (hits + free))
        data = np.full(hits.shape, UNKNOWN, dtype=np.int8)
        data[seen] = FREE
        data[occupied] = OCCUPIED
        rows = np.flatnonzero(seen.any(axis=1))
        cols = np.flatnonzero(seen.any(axis=0))
        r0, r1 = max(rows[0] - 1, 0), min(rows[-1] + 2, data.shape[0])
        c0, c1 = max(cols[0] - 1, 0), min(cols[-1] + 2, data.shape[1])
        origin = (float(self._origin[0] + c0 * res), float(self._origin[1] + r0 * res))
        return OccupancyGrid(np.ascontiguousarray(data[r0:r1, c0:c1]), res, origin)
