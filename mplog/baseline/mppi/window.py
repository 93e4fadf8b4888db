"""Nav2's local costmap as the MPPI controller sees it: a rolling window of costmap_2d costs.

The costs are those of the static ground-truth map (``mplog.baseline.local_costmap``) with Nav2's inflation
settings; the window is a square of side ``CostmapSettings.window`` around the robot, re-centred every cycle
(nav2_params' local costmap: 3 m x 3 m, rolling). A point outside it is NO_INFORMATION, as it is to the
controller, and the local costmap does not track unknown space, so such a point counts as a collision.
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
        self.center = np.zeros(2)
        circumscribed = float(np.max(np.hypot(*costmap.footprint.T)))
        self.circumscribed_cost = inflation_cost(costmap, circumscribed)
        """CostCritic::findCircumscribedCost: below it no footprint can touch an obstacle (0 if the inflation
        radius is shorter than the circumscribed radius: then every costed point needs the footprint)."""

    def recentre(self, xy: ArrayLike) -> None:
        self.center = np.asarray(xy, dtype=float).reshape(-1)[:2].copy()

    def contains(self, xy: ArrayLike) -> NDArray[np.bool_]:
        return self.costmap.window_contains(self.center, np.asarray(xy, dtype=float))

    def cost_at(self, xy: ArrayLike) -> NDArray[np.uint8]:
        """costmap_2d cost of points (..., 2); NO_INFORMATION off the window or the map."""
        xy = np.asarray(xy, dtype=float)
        return np.where(self.contains(xy), self.costmap.cost_at(xy), np.uint8(NO_INFORMATION))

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
