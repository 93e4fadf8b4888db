"""Nav2's local costmap as the MPPI controller sees it: a rolling window of costmap_2d costs.

The costs are those of the static ground-truth map (``mplog.baseline.local_costmap``) with Nav2's inflation
settings; the window is a square of side ``CostmapSettings.window`` around the robot, re-centred every cycle
(nav2_params' local costmap: 3 m x 3 m, rolling). A point outside it is NO_INFORMATION, as it is to the
controller, and the local costmap does not track unknown space, so such a point counts as a collision.

Like Nav2's local costmap, the window holds its own copy of the costs (60 x 60 cells at 0.05 m, with a
border of NO_INFORMATION), refreshed as it moves, so what a cycle costs does not depend on the map's size.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mplog.baseline.local_costmap import INSCRIBED, NO_INFORMATION, LocalCostmap
from mplog.geometry import FloatArray


class RollingWindow:
    """Point and footprint costs inside the window centred at ``center`` (x, y)."""

    def __init__(self, costmap: LocalCostmap) -> None:
        self.costmap = costmap
        self.size = costmap.window_cells
        circumscribed = float(np.max(np.hypot(*costmap.footprint.T)))
        self.circumscribed_cost = inflation_cost(costmap, circumscribed)
        """CostCritic::findCircumscribedCost: below it no footprint can touch an obstacle (0 if the inflation
        radius is shorter than the circumscribed radius: then every costed point needs the footprint)."""
        self._costs = np.full((self.size + 2, self.size + 2), NO_INFORMATION, dtype=np.uint8)
        """The window's costs, row and column shifted by one for the NO_INFORMATION border."""
        self.recentre(np.zeros(2))

    def recentre(self, xy: ArrayLike) -> None:
        """Move the window's centre to ``xy`` and copy the costs under it (its first cell as
        ``LocalCostmap.window_contains`` aligns it)."""
        self.center = np.asarray(xy, dtype=float).reshape(-1)[:2].copy()
        grid, n = self.costmap.grid, self.size
        self._first = grid.cell_of(self.center - 0.5 * self.costmap.settings.window)
        rows, cols = grid.shape
        r0, c0 = (int(v) for v in self._first)
        inner = self._costs[1:-1, 1:-1]
        inner.fill(NO_INFORMATION)
        top, left = max(r0, 0), max(c0, 0)
        bottom, right = min(r0 + n, rows), min(c0 + n, cols)
        if top < bottom and left < right:
            inner[top - r0 : bottom - r0, left - c0 : right - c0] = self.costmap.costs[top:bottom, left:right]

    def _cells(self, xy: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Window row and column of points (..., 2), as ``Grid.cell_of`` computes cells; may be off the window."""
        xy = np.asarray(xy, dtype=float)
        grid = self.costmap.grid
        col = np.floor((xy[..., 0] - grid.origin[0]) / grid.resolution).astype(np.int64) - self._first[1]
        row = np.floor((xy[..., 1] - grid.origin[1]) / grid.resolution).astype(np.int64) - self._first[0]
        return row, col

    def contains(self, xy: ArrayLike) -> NDArray[np.bool_]:
        row, col = self._cells(xy)
        n = self.size
        return (row >= 0) & (row < n) & (col >= 0) & (col < n)

    def cost_at(self, xy: ArrayLike) -> NDArray[np.uint8]:
        """costmap_2d cost of points (..., 2); NO_INFORMATION off the window or the map."""
        row, col = self._cells(xy)
        n = self.size
        return self._costs[np.clip(row + 1, 0, n + 1), np.clip(col + 1, 0, n + 1)]

    def footprint_cost(self, poses: ArrayLike) -> FloatArray:
        """The footprint's cost at poses (..., 3): -1 on a lethal cell, -2 where nothing is known, else the
        highest cost under it (``LocalCostmap.footprint_cost``, with the window's edge as unknown)."""
        poses = np.asarray(poses, dtype=float)
        cost = self.costmap.footprint_cost(poses)
        return np.where(self.contains(poses[..., :2]), cost, -2.0)


def inflation_cost(costmap: LocalCostmap, distance: float) -> float:
    """InflationLayer::computeCost at ``distance`` metres from an obstacle; 0 beyond the inflation radius."""
    s = costmap.settings
    if distance > s.inflation_radius:
        return 0.0
    if distance <= costmap.inscribed_radius:
        return float(INSCRIBED)
    return float(np.floor((INSCRIBED - 1) * np.exp(-s.cost_scaling_factor * (distance - costmap.inscribed_radius))))
