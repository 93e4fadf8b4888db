"""The planner's obstacle-aware heuristic: a lower bound on the path length from any point to a goal region.

Computed on a coarse grid (``cell`` metres, a whole number of costmap cells) so that a 100 m x 60 m map at
5 cm takes one Dijkstra over 150,000 corners instead of 2.4 million cells, and kept per goal, so
replanning to the same goal reuses it. It is admissible by construction:

- a coarse cell is open when it holds a costmap cell whose centre is at least ``robot_radius - resolution /
  sqrt(2)`` from every obstacle centre. Every point of a plan lies in one, between collision samples too: a
  point half the sample spacing from a traversable sample is in a cell at most that plus a cell diagonal
  nearer to obstacles, which the margin covers (``costmap.py``); a point of an escaping path is at least
  ``robot_radius`` from every obstacle square, and its cell centre at most half a diagonal nearer;
- ``corner_field.corner_field`` gives, from every corner of the coarse grid, at most
  ``CORNER_FIELD_OVERSTATEMENT`` times the length of any curve inside the open cells to a corner near the goal
  region;
- a point ``p`` in a cell with corner ``c`` is joined to ``c`` inside that cell (at most a cell diagonal), and
  so is the end of a plan to the nearest corner of its own cell (at most half a diagonal). So every plan
  from anywhere in the cell is at least ``field(c) / CORNER_FIELD_OVERSTATEMENT`` less one and a half
  diagonals long, for each of the cell's corners: one table lookup per state.

The bound is taken with the straight line (whichever is larger) and, like it, scaled by the least cost a
primitive pays per metre. A bound of infinity means no plan from there can reach the goal.
"""

from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np
from numpy.typing import NDArray

from mplog.geometry import FloatArray
from mplog.planning.corner_field import CORNER_FIELD_OVERSTATEMENT, corner_field
from mplog.planning.costmap import Costmap

CACHED_GOALS = 4
"""Goals whose corner fields are kept (a navigator replans to one goal; a benchmark alternates few)."""


class ObstacleBound:
    """Lower bounds on the path length to goal regions on one costmap; corner fields cached per goal."""

    def __init__(self, costmap: Costmap, cell: float) -> None:
        res = costmap.resolution
        self.factor = max(1, round(cell / res))
        self.cell = self.factor * res
        self.origin = costmap.grid.origin
        rows, cols = costmap.grid.shape
        f = self.factor
        rc, cc = math.ceil(rows / f), math.ceil(cols / f)
        reachable = np.zeros((rc * f, cc * f), dtype=bool)
        reachable[:rows, :cols] = costmap.clearance >= costmap.robot_radius - res / math.sqrt(2.0)
        self.open = np.asarray(reachable.reshape(rc, f, cc, f).any(axis=(1, 3)))
        self._tables: OrderedDict[tuple[float, float, float], FloatArray] = OrderedDict()
        self._flat: OrderedDict[tuple[float, float, float], FloatArray] = OrderedDict()

    def table(self, goal_xy: FloatArray, tolerance: float) -> FloatArray:
        """(rows, cols) of the coarse grid: a lower bound (metres, inf if unreachable) on the path length from any
        point of each cell to the goal region: ``max(field(c)) / CORNER_FIELD_OVERSTATEMENT`` over the cell's corners,
        less a cell diagonal (to that corner) and half a diagonal (at the goal)."""
        key = (float(goal_xy[0]), float(goal_xy[1]), float(tolerance))
        if key in self._tables:
            self._tables.move_to_end(key)
            return self._tables[key]
        rows, cols = self.open.shape
        cy = self.origin[1] + self.cell * np.arange(rows + 1)
        cx = self.origin[0] + self.cell * np.arange(cols + 1)
        near = np.hypot(cx[None, :] - goal_xy[0], cy[:, None] - goal_xy[1]) <= tolerance + self.cell / math.sqrt(2.0)
        if not near.any():  # a goal region smaller than a cell: its cell's corners
            r, c = self.cell_of(goal_xy[None, :])
            near[int(r[0]) : int(r[0]) + 2, int(c[0]) : int(c[0]) + 2] = True
        field = corner_field(self.open, near, self.cell)
        corners = np.maximum(np.maximum(field[:-1, :-1], field[:-1, 1:]), np.maximum(field[1:, :-1], field[1:, 1:]))
        result = np.maximum(corners / CORNER_FIELD_OVERSTATEMENT - 1.5 * math.sqrt(2.0) * self.cell, 0.0)
        self._tables[key] = result
        if len(self._tables) > CACHED_GOALS:
            self._tables.popitem(last=False)
        return result

    def flat_table(self, goal_xy: FloatArray, tolerance: float) -> FloatArray:
        """``table`` padded by one cell copying its edge and raveled, for the planner's inline lookup: the bound at
        a point with coarse row ``r`` and column ``c`` (one off the grid at most) is at ``(r + 1) * (cols + 2) + c +
        1``, the value of the nearest cell of the grid, as ``table`` clipped would give."""
        key = (float(goal_xy[0]), float(goal_xy[1]), float(tolerance))
        if key not in self._flat:
            self._flat[key] = np.pad(self.table(goal_xy, tolerance), 1, mode="edge").ravel()
            if len(self._flat) > CACHED_GOALS:
                self._flat.popitem(last=False)
        self._flat.move_to_end(key)
        return self._flat[key]

    def cell_of(self, xy: FloatArray) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Row and column in the coarse grid of map-frame points (n, 2); may be off the grid."""
        col = np.floor((xy[:, 0] - self.origin[0]) / self.cell).astype(np.int64)
        row = np.floor((xy[:, 1] - self.origin[1]) / self.cell).astype(np.int64)
        return row, col
