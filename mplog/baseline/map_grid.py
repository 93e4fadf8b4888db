"""Distances on the grid to a set of target cells, as base_local_planner's MapGrid computes them.

A breadth-first wave from the targets over the 4-connected cells the robot's centre may enter (cost below
inscribed), counting cells: the DWA's path distance (targets: the global plan's cells) and goal distance
(target: the local goal) maps. Cells the wave cannot enter hold ``obstacle_value``, cells it never reaches
``unreachable_value``, both larger than any distance, as in ROS.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from mplog.baseline.local_costmap import INSCRIBED
from mplog.geometry import FloatArray


class MapGrid:
    """The 4-connected graph of a cost grid's passable cells, built once, and wave distances on it."""

    def __init__(self, costs: NDArray[np.uint8]) -> None:
        self.shape = (int(costs.shape[0]), int(costs.shape[1]))
        rows, cols = self.shape
        self.passable = costs < INSCRIBED
        self.obstacle_value = float(rows * cols)
        self.unreachable_value = self.obstacle_value + 1.0
        ids = np.arange(rows * cols).reshape(rows, cols)
        across = self.passable[:, :-1] & self.passable[:, 1:]
        along = self.passable[:-1, :] & self.passable[1:, :]
        a = np.concatenate([ids[:, :-1][across], ids[:-1, :][along]])
        b = np.concatenate([ids[:, 1:][across], ids[1:, :][along]])
        n = rows * cols
        self._graph = csr_matrix((np.ones(2 * a.size), (np.concatenate([a, b]), np.concatenate([b, a]))), shape=(n, n))

    def distances(self, targets_rc: ArrayLike) -> FloatArray:
        """(rows, cols) cells from each cell to the nearest target cell (rows, cols given as (K, 2)).

        A target on an impassable cell still starts the wave (ROS marks it 0 and spreads from it), so its
        passable neighbours are one cell away.
        """
        rows, cols = self.shape
        rc = np.asarray(targets_rc, dtype=np.int64).reshape(-1, 2)
        out = np.full(rows * cols, self.unreachable_value)
        if rc.size:
            flat = np.unique(rc[:, 0] * cols + rc[:, 1])
            free = self.passable.ravel()[flat]
            if free.any():
                out = np.minimum(out, self._wave(flat[free]))
            blocked = flat[~free]
            if blocked.size:
                neighbours = self._passable_neighbours(blocked)
                if neighbours.size:
                    out = np.minimum(out, self._wave(neighbours) + 1.0)
                out[blocked] = 0.0
        out = np.where(np.isinf(out), self.unreachable_value, out)
        out = np.where(self.passable.ravel() | (out == 0.0), out, self.obstacle_value)
        return out.reshape(rows, cols)

    def _wave(self, sources: NDArray[np.int64]) -> FloatArray:
        return dijkstra(self._graph, directed=False, indices=sources, unweighted=True, min_only=True)

    def _passable_neighbours(self, cells: NDArray[np.int64]) -> NDArray[np.int64]:
        rows, cols = self.shape
        r, c = np.divmod(cells, cols)
        nr = np.concatenate([r - 1, r + 1, r, r])
        nc = np.concatenate([c, c, c - 1, c + 1])
        ok = (nr >= 0) & (nr < rows) & (nc >= 0) & (nc < cols)
        flat = nr[ok] * cols + nc[ok]
        return np.unique(flat[self.passable.ravel()[flat]])
