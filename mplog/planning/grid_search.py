"""Search on grid cells: 8-connected A* (the planning benchmark's baseline and the suite's reachability check)
and the cost field to a goal over per-cell costs (normal navigation's global planner,
``mplog.baseline.global_planner``).

A* searches the costmap's ``traversable`` cells (where the robot's centre may stand), moving to the 8
neighbours at a cost of one cell or one cell diagonal. It does not cut corners (a diagonal move needs both
cells beside it free), so its path can be followed by a tracking controller. The cost field weighs each step
by the cost of the cell it enters and does not cut corners either.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from mplog.errors import PlanningError
from mplog.geometry import FloatArray
from mplog.planning.costmap import Costmap

_MOVES = ((0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1))


@dataclass(frozen=True)
class GridPath:
    xy: FloatArray
    """(N, 2) map-frame centres of the cells from start to goal."""
    length: float
    """Metres along the cells' centres."""
    expansions: int
    planning_time: float
    """Seconds the search took."""


def cost_field(enter: FloatArray, goal_rc: tuple[int, int]) -> tuple[FloatArray, NDArray[np.int64]]:
    """The least cost from every cell to ``goal_rc`` over 8-connected steps, each costing its length in cells
    (1 or sqrt 2) times ``enter`` of the cell it enters (inf: it cannot be entered), without cutting corners;
    and the flat index of each cell's next cell on that path (negative where there is none).

    A path may leave a cell it could not enter, as a robot leaves the cell it stands in: every cell that has an
    enterable neighbour gets a cost. Computed from the goal over the reversed steps, once for every start.
    """
    graph = _step_graph(enter)
    goal = int(np.ravel_multi_index(goal_rc, enter.shape))
    field, following = dijkstra(graph.T.tocsr(), directed=True, indices=goal, return_predecessors=True)
    return field.reshape(enter.shape), following.astype(np.int64).reshape(enter.shape)


def follow(following: NDArray[np.int64], start_rc: tuple[int, int]) -> NDArray[np.int64]:
    """(N, 2) rows and columns from ``start_rc`` along ``cost_field``'s next cells to the goal (its own cell)."""
    shape = following.shape
    flat = following.ravel()
    i = int(np.ravel_multi_index(start_rc, shape))
    cells = [i]
    while flat[i] >= 0:
        i = int(flat[i])
        cells.append(i)
    return np.stack(np.unravel_index(np.array(cells), shape), axis=-1)


def grid_astar(
    costmap: Costmap,
    start_xy: ArrayLike,
    goal_xy: ArrayLike,
    max_expansions: int | None = None,
) -> GridPath:
    """The shortest 8-connected path of traversable cells from the cell of ``start_xy`` to that of ``goal_xy``."""
    t0 = time.perf_counter()
    grid = costmap.grid
    for name, xy in (("start", start_xy), ("goal", goal_xy)):
        if not bool(costmap.is_traversable(xy)):
            where = "off the map" if not bool(grid.contains(xy)) else "inside an obstacle or too close to one"
            raise PlanningError(f"grid planner: {name} {tuple(np.round(np.asarray(xy, float), 3))} is {where}")
    width = grid.shape[1] + 2  # one blocked cell of padding on every side, so neighbour indices never wrap
    free = bytes(np.pad(costmap.traversable, 1, constant_values=False).ravel().astype(np.uint8))
    (sr, sc), (gr, gc) = (tuple(int(v) + 1 for v in grid.cell_of(xy)) for xy in (start_xy, goal_xy))
    start, goal = sr * width + sc, gr * width + gc
    res, diag = grid.resolution, grid.resolution * math.sqrt(2.0)
    moves = [(dr * width + dc, dr, dc, diag if dr and dc else res) for dr, dc in _MOVES]
    g = {start: 0.0}
    parent = {start: -1}
    closed = set()

    def h(i: int) -> float:
        dr, dc = abs(i // width - gr), abs(i % width - gc)
        return res * (max(dr, dc) + (math.sqrt(2.0) - 1.0) * min(dr, dc))

    heap = [(h(start), 0.0, start)]
    expansions = 0
    while heap:
        _, _, i = heapq.heappop(heap)
        if i in closed:
            continue
        closed.add(i)
        expansions += 1
        if i == goal:
            break
        if max_expansions is not None and expansions >= max_expansions:
            raise PlanningError(f"grid planner: stopped after {expansions} expansions without reaching the goal")
        gi = g[i]
        for step, dr, dc, cost in moves:
            j = i + step
            if not free[j] or j in closed:
                continue
            if dr and dc and not (free[i + dr * width] and free[i + dc]):
                continue
            gj = gi + cost
            if gj < g.get(j, math.inf):
                g[j] = gj
                parent[j] = i
                heapq.heappush(heap, (gj + h(j), -gj, j))
    else:
        raise PlanningError(
            "grid planner: no path of free cells joins start and goal for a robot of radius "
            f"{costmap.robot_radius:.2f} m"
        )
    cells = []
    i = goal
    while i != -1:
        cells.append((i // width - 1, i % width - 1))
        i = parent[i]
    xy = grid.center_of(np.array(cells[::-1]))
    return GridPath(xy=xy, length=g[goal], expansions=expansions, planning_time=time.perf_counter() - t0)


def _step_graph(enter: FloatArray) -> csr_matrix:
    """Directed steps between 8-neighbouring cells into every cell with a finite ``enter`` (out of any cell),
    weighted by the step's length in cells x ``enter`` of the cell entered; a diagonal step needs both cells
    beside it enterable (no corner cutting)."""
    rows, cols = enter.shape
    ids = np.arange(rows * cols).reshape(rows, cols)
    open_ = np.isfinite(enter)
    src: list[NDArray[np.int64]] = []
    dst: list[NDArray[np.int64]] = []
    weight: list[FloatArray] = []
    for dr, dc in _MOVES:
        (r_from, r_to), (c_from, c_to) = _shifted(rows, dr), _shifted(cols, dc)
        ok = open_[r_to, c_to]
        if dr and dc:
            ok = ok & open_[r_from, c_to] & open_[r_to, c_from]
        src.append(ids[r_from, c_from][ok])
        dst.append(ids[r_to, c_to][ok])
        weight.append(math.hypot(dr, dc) * enter[r_to, c_to][ok])
    n = rows * cols
    return csr_matrix((np.concatenate(weight), (np.concatenate(src), np.concatenate(dst))), shape=(n, n))


def _shifted(n: int, d: int) -> tuple[slice, slice]:
    """Slices of indices ``i`` and ``i + d`` over the ``i`` for which both lie in ``range(n)``."""
    return slice(max(0, -d), n - max(0, d)), slice(max(0, d), n + min(0, d))
