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
