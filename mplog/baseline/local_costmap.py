"""The costs ROS's costmap_2d would hold for the world's grid, and the robot's footprint laid on them.

Cost values follow costmap_2d: 254 (lethal) on an obstacle cell, 253 (inscribed) where the robot's centre
would put its inscribed circle on an obstacle, then ``252 * exp(-cost_scaling_factor * (d - inscribed))``
out to ``inflation_radius``, 0 beyond; 255 (no information) off the map. ``d`` is the distance from a
cell's centre to the nearest obstacle cell's centre, which ``Costmap.clearance`` already holds, so the
obstacles are exactly those the global planner and the motion-primitive planner see.

The map is the world's ground truth, static and fully known: nothing is marked or cleared from sensor data
(the baselines page of the manual says how this differs from move_base). The rolling local window of a local
costmap is a square of side ``window`` around the robot (``LocalCostmap.window_contains``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mplog.errors import ConfigError
from mplog.geometry import FloatArray
from mplog.planning.costmap import Costmap

NO_INFORMATION = 255
LETHAL = 254
INSCRIBED = 253


@dataclass(frozen=True)
class CostmapSettings:
    """costmap_2d's inflation and footprint settings (its defaults), and the local window's size."""

    inflation_radius: float = 0.55
    cost_scaling_factor: float = 10.0
    footprint_padding: float = 0.01
    window: float = 10.0
    """Side (m) of the rolling local costmap (jackal_navigation's local_costmap: 10 m x 10 m)."""

    def __post_init__(self) -> None:
        for name in ("inflation_radius", "cost_scaling_factor", "window"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"costmap setting {name} must be a positive number, got {value}")
        if not (math.isfinite(self.footprint_padding) and self.footprint_padding >= 0):
            raise ConfigError(f"costmap footprint_padding must be zero or positive, got {self.footprint_padding}")


class LocalCostmap:
    """costmap_2d cost values over a ``Costmap``'s grid, with the robot's (padded) footprint."""

    def __init__(self, costmap: Costmap, footprint: ArrayLike, settings: CostmapSettings | None = None) -> None:
        self.settings = settings or CostmapSettings()
        self.grid = costmap.grid
        self.resolution = costmap.resolution
        polygon = np.asarray(footprint, dtype=float).reshape(-1, 2)
        self.footprint = polygon + np.sign(polygon) * self.settings.footprint_padding
        """(V, 2) footprint polygon in base_link, padded as costmap_2d pads it."""
        self.inscribed_radius = _inscribed_radius(self.footprint)
        self.costs = inflated_costs(costmap, self.inscribed_radius, self.settings)
        """(rows, cols) uint8 costmap_2d cost of every cell."""
        self._perimeter = _perimeter_points(self.footprint, self.resolution)
        self._reach = float(np.max(np.hypot(*self.footprint.T)))
        self._costs_flat = self.costs.ravel()
        self._clearance_flat = costmap.clearance.ravel()
        self.window_cells = round(self.settings.window / self.resolution)
        """Cells along a side of the rolling local window."""

    def cost_at(self, xy: ArrayLike) -> NDArray[np.uint8]:
        """Cost of the cells holding map-frame points (..., 2); no information off the map."""
        index, inside = self._flat_index(np.asarray(xy, dtype=float))
        return np.where(inside, self._costs_flat[index], np.uint8(NO_INFORMATION))

    def footprint_cost(self, poses: ArrayLike, scale: ArrayLike = 1.0) -> FloatArray:
        """base_local_planner's footprint cost of poses (..., 3) with the footprint scaled by ``scale`` (...):
        -1 if an edge of the footprint touches a lethal cell, -2 if one lies where nothing is known (or the
        centre is off the map), else the highest cost under the edges and the centre.

        Only poses near an obstacle lay the footprint down: a pose whose centre cell is farther from every
        obstacle than the inflation radius plus the (scaled) footprint's reach has zero cost under every
        edge (cell-centre distances change by at most the distance between the cells).
        """
        poses = np.asarray(poses, dtype=float)
        shape = poses.shape[:-1]
        flat = poses.reshape(-1, 3)
        scale = np.broadcast_to(np.asarray(scale, dtype=float), shape).reshape(-1)
        index, inside = self._flat_index(flat[:, :2])
        out = np.where(inside, self._costs_flat[index], NO_INFORMATION).astype(float)
        reach = self.settings.inflation_radius + self._reach * scale + self.resolution * math.sqrt(2.0) + 1e-9
        near = inside & (self._clearance_flat[index] <= reach)
        if near.any():
            out[near] = self._laid_footprint_cost(flat[near], scale[near])
        out[~inside] = -2.0
        return out.reshape(shape)

    def _laid_footprint_cost(self, poses: FloatArray, scale: FloatArray) -> FloatArray:
        """``footprint_cost`` by laying the footprint's outline on the grid at every pose (N, 3): points one
        cell apart along each edge, the cells an 8-connected line through them (costmap_2d's Bresenham) covers."""
        c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
        px = scale[:, None] * self._perimeter[:, 0]
        py = scale[:, None] * self._perimeter[:, 1]
        outline = np.empty((len(poses), len(self._perimeter), 2))
        np.add(poses[:, :1], c * px - s * py, out=outline[..., 0])
        np.add(poses[:, 1:2], s * px + c * py, out=outline[..., 1])
        edge = self.cost_at(outline)
        highest = np.maximum(edge.max(axis=-1), self.cost_at(poses[:, :2])).astype(float)
        out = np.where((edge == LETHAL).any(axis=-1), -1.0, highest)
        return np.where((edge == NO_INFORMATION).any(axis=-1), -2.0, out)

    def _flat_index(self, xy: FloatArray) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """Flat cell indices (clipped onto the grid) of points (..., 2), and whether each is on the grid."""
        rows, cols = self.grid.shape
        col = np.floor((xy[..., 0] - self.grid.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((xy[..., 1] - self.grid.origin[1]) / self.resolution).astype(np.int64)
        inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
        return np.clip(row, 0, rows - 1) * cols + np.clip(col, 0, cols - 1), inside

    def window_contains(self, center: ArrayLike, xy: ArrayLike) -> NDArray[np.bool_]:
        """Whether map-frame points (..., 2) fall in the rolling window (cell-aligned) centred at ``center``."""
        half = 0.5 * self.settings.window
        lo = self.grid.cell_of(np.asarray(center, dtype=float)[:2] - half)
        rc = self.grid.cell_of(xy) - lo
        n = self.window_cells
        return (rc[..., 0] >= 0) & (rc[..., 0] < n) & (rc[..., 1] >= 0) & (rc[..., 1] < n)


def inflated_costs(costmap: Costmap, inscribed_radius: float, settings: CostmapSettings) -> NDArray[np.uint8]:
    """costmap_2d's InflationLayer costs (uint8, rows x cols) from the costmap's clearance."""
    d = costmap.clearance
    decay = (INSCRIBED - 1) * np.exp(-settings.cost_scaling_factor * (d - inscribed_radius))
    cost = np.where(d <= settings.inflation_radius, np.floor(decay), 0.0)
    cost = np.where(d <= inscribed_radius, INSCRIBED, cost)
    return np.where(costmap.obstacle, LETHAL, cost).astype(np.uint8)


def _inscribed_radius(polygon: FloatArray) -> float:
    """Distance from base_link to the nearest edge of the footprint polygon."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", -a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    return float(np.min(np.hypot(*(a + t[:, None] * ab).T)))


def _perimeter_points(polygon: FloatArray, spacing: float) -> FloatArray:
    """(P, 2) points along the polygon's closed outline, no farther apart than ``spacing``."""
    out = []
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / spacing))
        out.append(a + np.linspace(0.0, 1.0, n, endpoint=False)[:, None] * (b - a))
    return np.concatenate(out)
