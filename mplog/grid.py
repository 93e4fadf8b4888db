"""A 2D occupancy grid in the map frame, with the conventions of ROS nav_msgs/OccupancyGrid.

``data[row, col]`` holds -1 (unknown), 0 (free) to 100 (occupied); row 0 is the lowest y and
column 0 the lowest x; ``origin`` is the map-frame position of the corner of cell (0, 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mplog.errors import InputError
from mplog.geometry import FloatArray

UNKNOWN = -1
FREE = 0
OCCUPIED = 100


@dataclass(frozen=True)
class OccupancyGrid:
    data: NDArray[np.int8]
    resolution: float
    origin: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        if self.data.ndim != 2:
            raise InputError("occupancy grid data must be two-dimensional")
        if not (np.isfinite(self.resolution) and self.resolution > 0):
            raise InputError(f"occupancy grid resolution must be positive, got {self.resolution}")

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.data.shape[0]), int(self.data.shape[1])

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """xmin, xmax, ymin, ymax of the grid in the map frame (as matplotlib's imshow wants it)."""
        rows, cols = self.shape
        x0, y0 = self.origin
        return x0, x0 + cols * self.resolution, y0, y0 + rows * self.resolution

    def cell_of(self, xy: ArrayLike) -> NDArray[np.int64]:
        """Row and column (..., 2) of the cells holding map-frame points (..., 2); may be off the grid."""
        xy = np.asarray(xy, dtype=float)
        col = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return np.stack([row, col], axis=-1)

    def center_of(self, rc: ArrayLike) -> FloatArray:
        """Map-frame centres (..., 2) of cells given as row, column (..., 2)."""
        rc = np.asarray(rc, dtype=float)
        x = self.origin[0] + (rc[..., 1] + 0.5) * self.resolution
        y = self.origin[1] + (rc[..., 0] + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    def contains(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """Whether map-frame points (..., 2) fall on the grid."""
        rc = self.cell_of(xy)
        rows, cols = self.shape
        return (rc[..., 0] >= 0) & (rc[..., 0] < rows) & (rc[..., 1] >= 0) & (rc[..., 1] < cols)

    def value_at(self, xy: ArrayLike, outside: int = UNKNOWN) -> NDArray[np.int8]:
        """Cell values at map-frame points (..., 2); ``outside`` for points off the grid."""
        rc = self.cell_of(xy)
        inside = self.contains(xy)
        rows, cols = self.shape
        values = self.data[np.clip(rc[..., 0], 0, rows - 1), np.clip(rc[..., 1], 0, cols - 1)]
        return np.where(inside, values, np.int8(outside)).astype(np.int8)

    def cell_centers(self) -> FloatArray:
        """Map-frame centres (rows, cols, 2) of every cell."""
        rows, cols = self.shape
        rr, cc = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
        return self.center_of(np.stack([rr, cc], axis=-1))
