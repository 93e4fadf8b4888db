"""Hand-made primitive sets and grids for the planner's tests: arcs and straights by forward kinematics."""

from __future__ import annotations

import numpy as np

from mplog.grid import FREE, OCCUPIED, OccupancyGrid
from mplog.primitives.primitive import MotionPrimitive


def arc(v: float, w: float, samples: int = 5, dt: float = 0.2) -> MotionPrimitive:
    """The unicycle motion of a constant command (v, w), sampled ``samples`` times ``dt`` apart."""
    t = dt * np.arange(1, samples + 1)
    yaw = w * t
    if abs(w) < 1e-12:
        x, y = v * t, np.zeros_like(t)
    else:
        x, y = v / w * np.sin(yaw), v / w * (1.0 - np.cos(yaw))
    return MotionPrimitive(
        commands=np.tile([v, w], (samples, 1)),
        dt=np.full(samples, dt),
        path=np.column_stack([x, y, yaw]),
        source="kinematics",
    )


def arc_library(
    speeds: tuple[float, ...] = (0.5, 1.0), rates: tuple[float, ...] = (-1.0, -0.5, 0.0, 0.5, 1.0)
) -> list[tuple[int, MotionPrimitive]]:
    """(cluster id, primitive) pairs for every speed x turn rate, plus turning in place both ways."""
    prims = [arc(v, w) for v in speeds for w in rates] + [arc(0.0, 1.0), arc(0.0, -1.0)]
    return list(enumerate(prims))


def empty_grid(size: float = 6.0, resolution: float = 0.05, origin: tuple[float, float] = (-3.0, -3.0)):
    n = round(size / resolution)
    return OccupancyGrid(np.full((n, n), FREE, dtype=np.int8), resolution, origin)


def with_cells(grid: OccupancyGrid, cells: list[tuple[int, int]], value: int = OCCUPIED) -> OccupancyGrid:
    data = grid.data.copy()
    for r, c in cells:
        data[r, c] = value
    return OccupancyGrid(data, grid.resolution, grid.origin)


def distance_to_world(world, xy: np.ndarray) -> np.ndarray:
    """Exact distance (metres) from points (N, 2) to the nearest box or cylinder of a world; 0 inside one."""
    xy = np.asarray(xy, dtype=float)
    best = np.full(len(xy), np.inf)
    for b in world.boxes:
        c, s = np.cos(b.yaw), np.sin(b.yaw)
        dx, dy = xy[:, 0] - b.center[0], xy[:, 1] - b.center[1]
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        ox = np.maximum(np.abs(lx) - 0.5 * b.size[0], 0.0)
        oy = np.maximum(np.abs(ly) - 0.5 * b.size[1], 0.0)
        best = np.minimum(best, np.hypot(ox, oy))
    for cyl in world.cylinders:
        d = np.hypot(xy[:, 0] - cyl.center[0], xy[:, 1] - cyl.center[1]) - cyl.radius
        best = np.minimum(best, np.maximum(d, 0.0))
    return best


def distance_to_cells(grid: OccupancyGrid, xy: np.ndarray, threshold: int = 50) -> np.ndarray:
    """Exact distance (metres) from points (N, 2) to the nearest occupied cell square of a grid."""
    rc = np.argwhere(grid.data >= threshold)
    lo = np.column_stack([grid.origin[0] + rc[:, 1] * grid.resolution, grid.origin[1] + rc[:, 0] * grid.resolution])
    hi = lo + grid.resolution
    xy = np.asarray(xy, dtype=float)[:, None, :]
    gap = np.maximum(np.maximum(lo[None] - xy, xy - hi[None]), 0.0)
    return np.hypot(gap[..., 0], gap[..., 1]).min(axis=1)


def densify(poses: np.ndarray, step: float = 0.005) -> np.ndarray:
    """Points (M, 2) along the straight segments joining poses (N, >=2), at most ``step`` apart."""
    pts = [poses[:1, :2]]
    for a, b in zip(poses[:-1, :2], poses[1:, :2], strict=True):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
        pts.append(a + (np.arange(1, n + 1)[:, None] / n) * (b - a))
    return np.vstack(pts)
