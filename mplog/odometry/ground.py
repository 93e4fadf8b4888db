"""The ground under and around the robot: the floor height it started on, and a map of the ground seen so far.

Heights for leaving floor returns out are measured through the nominal sensor mount (not the odometry's
tilt, which drifts), so a return's height above the floor under the robot is the same whichever way the
odometry thinks the sensor leans. The floor at the start is the most common height (2 cm bins) among
returns well below the sensor and away from the robot's own body, which on any floor a lidar sees is
the floor itself.

Ground following (``GroundMap``): with the floor left out of registration, KISS-ICP cannot pin down the
base's tilt and height; pressing the base flat after each scan is right only indoors. Instead, the
ground seen in each scan is kept as a height map in the map frame (cells whose returns are flat: a
floor, a ramp, a box top; not walls), and the base's roll, pitch and height after each scan are those
that bring the scan's ground onto the map. A ramp seen from the floor is mapped before the robot climbs
it, so on the ramp the base keeps the ramp's pitch and roll; where nothing mapped is in view, the
odometry's tilt is kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from mplog.geometry import FloatArray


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


class GroundMap:
    """Heights of the ground seen so far, on a grid of ``cell`` metres in the map frame, and the tilt and
    height of the base that fit a scan's ground to it.

    A cell of one scan is ground where its returns span less than ``flat`` metres in height (a floor, a
    ramp, a box top; not a wall or a box side): its mean height is an observation of the surface. Only
    returns below ``top`` (base_link; the sensor's height: a surface seen from above) between ``reach``
    metres around the base count. The map keeps the running mean of each cell's observations, so a ramp
    seen from the floor is known before the robot climbs it, and the base's roll, pitch and height are
    what brings the scan's ground cells onto the map's (least squares, three times on tighter gates: the
    worst-fitting cells are left out).
    """

    def __init__(
        self, top: float, cell: float = 0.25, flat: float = 0.1, reach: tuple[float, float] = (1.0, 15.0)
    ) -> None:
        self.top, self.cell, self.flat, self.reach = top, cell, flat, reach
        self._keys = np.zeros(0, dtype=np.int64)
        self._sum = np.zeros(0)
        self._count = np.zeros(0)

    def _key(self, world_xy: FloatArray) -> np.ndarray:
        ij = np.floor(world_xy / self.cell).astype(np.int64)
        return ij[:, 0] * _KEY_STRIDE + ij[:, 1]

    def cells(self) -> tuple[np.ndarray, FloatArray, FloatArray]:
        """Every mapped cell: keys (sorted), mean heights and centres (n, 2) in the map frame."""
        i = np.floor_divide(self._keys + _KEY_STRIDE // 2, _KEY_STRIDE)
        j = self._keys - i * _KEY_STRIDE
        centres = (np.stack([i, j], axis=-1) + 0.5) * self.cell
        return self._keys, self._sum / np.maximum(self._count, 1), centres

    def _ground_cells(self, base_pose: FloatArray, in_base: FloatArray) -> tuple[np.ndarray, FloatArray, FloatArray]:
        """Cell keys, mean heights and base-relative world offsets (n, 3) of a scan's ground cells."""
        horizontal = np.hypot(in_base[:, 0], in_base[:, 1])
        pts = in_base[(horizontal > self.reach[0]) & (horizontal < self.reach[1]) & (in_base[:, 2] < self.top)]
        offsets = pts @ base_pose[:3, :3].T
        z = offsets[:, 2] + base_pose[2, 3]
        keys = self._key(offsets[:, :2] + base_pose[:2, 3])
        if keys.size == 0:  # nothing below the sensor in reach (a cloud of walls only, or an empty scan)
            return keys, z, offsets[:, :2]
        order = np.argsort(keys)
        keys, z, offsets = keys[order], z[order], offsets[order]
        starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
        counts = np.diff(np.r_[starts, len(keys)])
        low, high = np.minimum.reduceat(z, starts), np.maximum.reduceat(z, starts)
        mean = np.add.reduceat(z, starts) / counts
        mean_offset = np.add.reduceat(offsets[:, :2], starts, axis=0) / counts[:, None]
        flat = (counts >= 3) & (high - low < self.flat)
        return keys[starts][flat], mean[flat], mean_offset[flat]

    def heights_at(self, keys: np.ndarray) -> FloatArray:
        """Mapped heights of cells (NaN where never seen)."""
        out = np.full(len(keys), np.nan)
        if len(self._keys) == 0:
            return out
        i = np.searchsorted(self._keys, keys).clip(0, len(self._keys) - 1)
        known = self._keys[i] == keys
        out[known] = self._sum[i[known]] / self._count[i[known]]
        return out

    def heights_above(self, base_pose: FloatArray, in_base: FloatArray) -> FloatArray:
        """Heights (N,) of points (base_link) above the mapped ground under them, NaN where it is not mapped."""
        world = in_base @ base_pose[:3, :3].T + base_pose[:3, 3]
        return world[:, 2] - self.heights_at(self._key(world[:, :2]))

    def fit(self, base_pose: FloatArray, in_base: FloatArray) -> FloatArray | None:
        """``base_pose`` (4 x 4) with its roll, pitch and height corrected so that the scan's ground (points
        ``in_base``) lies on the map's; None where too few known ground cells are in view."""
        return self._fit(base_pose, *self._ground_cells(base_pose, in_base))[0]

    def follow(self, base_pose: FloatArray, in_base: FloatArray) -> tuple[FloatArray, bool]:
        """``fit``, then the scan's ground added to the map as seen from the corrected pose; whether it was fitted."""
        keys, mean, offset = self._ground_cells(base_pose, in_base)
        fitted, mean = self._fit(base_pose, keys, mean, offset)
        self._add(keys, mean)
        return (base_pose, False) if fitted is None else (fitted, True)

    def add(self, base_pose: FloatArray, in_base: FloatArray) -> None:
        """Add a scan's ground cells, seen from ``base_pose``."""
        keys, mean, _ = self._ground_cells(base_pose, in_base)
        self._add(keys, mean)

    def _fit(
        self, base_pose: FloatArray, keys: np.ndarray, mean: FloatArray, offset: FloatArray
    ) -> tuple[FloatArray | None, FloatArray]:
        """The corrected pose (None where it cannot be fitted) and the cells' heights as it sees them. The cells
        are binned once; each correction moves their heights to first order (the angles are small)."""
        mapped = self.heights_at(keys)
        total = np.zeros(3)
        for gate in (0.3, 0.1, 0.05):
            gap = mapped - mean
            use = np.isfinite(gap) & (np.abs(gap) < gate)
            if np.count_nonzero(use) < 30:
                return None, mean
            a = np.c_[np.ones(np.count_nonzero(use)), offset[use, 1], -offset[use, 0]]
            step, *_ = np.linalg.lstsq(a, gap[use], rcond=None)
            mean = mean + step[0] + step[1] * offset[:, 1] - step[2] * offset[:, 0]
            total += step
        return _tilted(base_pose, float(total[1]), float(total[2]), float(total[0])), mean

    def _add(self, keys: np.ndarray, mean: FloatArray) -> None:
        merged = np.union1d(self._keys, keys)
        sums, counts = np.zeros(len(merged)), np.zeros(len(merged))
        old = np.searchsorted(merged, self._keys)
        sums[old], counts[old] = self._sum, self._count
        new = np.searchsorted(merged, keys)
        sums[new] += mean
        counts[new] += 1
        self._keys, self._sum, self._count = merged, sums, counts


class DrivableGround:
    """The mapped ground a robot can drive on: the cells of a ``GroundMap`` reachable from where the robot
    stood through neighbouring cells whose heights differ by no more than its slope limit over a cell plus its
    step limit. A ramp is reached over its foot; its top beside an open side, a box top or a table are not.
    Cells once reached stay reached.
    """

    def __init__(self, top: float, max_slope_deg: float, max_step: float, seed_radius: float = 2.0) -> None:
        self.map = GroundMap(top=top)
        self.rise = max_step + self.map.cell * math.tan(math.radians(max_slope_deg))
        self.seed_radius = seed_radius
        self._reached = np.zeros(0, dtype=np.int64)

    def add(self, base_pose: FloatArray, in_base: FloatArray, floor_z: float) -> None:
        """Add a scan (points ``in_base``) seen from ``base_pose`` (4 x 4), whose wheels stand ``floor_z``
        below base_link, and grow the reached cells from the mapped ones around the robot."""
        self.map.add(base_pose, in_base)
        keys, heights, centres = self.map.cells()
        if len(keys) == 0:
            return
        under = (base_pose @ np.array([0.0, 0.0, floor_z, 1.0]))[:3]
        near = np.hypot(*(centres - under[:2]).T) < self.seed_radius
        seeds = keys[near & (np.abs(heights - under[2]) <= self.rise)]
        reached = np.union1d(self._reached, seeds)
        frontier = reached  # new cells may border any reached one
        offsets = np.array([1, -1, _KEY_STRIDE, -_KEY_STRIDE])
        while len(frontier):
            at = np.searchsorted(keys, frontier)
            candidates = (frontier[None, :] + offsets[:, None]).ravel()
            start = np.tile(heights[at], len(offsets))
            i = np.searchsorted(keys, candidates).clip(0, len(keys) - 1)
            step = (keys[i] == candidates) & (np.abs(heights[i] - start) <= self.rise)
            frontier = np.setdiff1d(candidates[step], reached)
            reached = np.union1d(reached, frontier)
        self._reached = reached

    def heights_at(self, world_xy: FloatArray) -> FloatArray:
        """Mapped heights (N,) of the drivable ground at map-frame points (N, 2), NaN where it is not drivable
        or not mapped."""
        keys = self.map._key(world_xy)
        out = self.map.heights_at(keys)
        if len(self._reached):
            i = np.searchsorted(self._reached, keys).clip(0, len(self._reached) - 1)
            out[self._reached[i] != keys] = np.nan
        else:
            out[:] = np.nan
        return out


_KEY_STRIDE = 1_000_003
"""A cell's key is its column times this plus its row (rows stay within half of it either side of zero)."""


def _tilted(base_pose: FloatArray, roll: float, pitch: float, dz: float) -> FloatArray:
    """The pose turned by small angles about the map's x and y axes at its origin and lifted by ``dz``; its
    heading kept."""
    turn = Rotation.from_rotvec([roll, pitch, 0.0]).as_matrix()
    r = turn @ base_pose[:3, :3]
    _, p, q = Rotation.from_matrix(r).as_euler("ZYX")
    yaw = float(np.arctan2(base_pose[1, 0], base_pose[0, 0]))
    out = base_pose.copy()
    out[:3, :3] = Rotation.from_euler("ZYX", [yaw, p, q]).as_matrix()
    out[2, 3] += dz
    return out
