"""The A* loop of ``astar.MotionPlanner``, compiled with numba.

Interpreted, an expansion was some thirty numpy calls on arrays of a few dozen primitives, and their call
overhead, not the arithmetic, set the planner's speed (about 65 us an expansion). Here the loop runs compiled
and comes back to Python only where Python must act: every 64 expansions (the time limit and progress), when
the node or open-list arrays must grow, and for an expansion that needs the costmap's exact obstacle distance
(a plan's start, where the escape rule applies, and poses outside traversable space). The operations are the
ones the numpy code made, in the same order, so plans are the same to the bit (``tests/test_plan_regression.py``):
numba keeps IEEE arithmetic (no fused multiply-add, no reassociation), its ``hypot``, ``cos``, ``%`` and
``rint`` match numpy's and Python's, and the open list pops in the order ``heapq`` pops (f, -g, node id) tuples.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from mplog.geometry import FloatArray

IntArray = NDArray[np.int64]

GOAL, EXHAUSTED, LIMIT, CHECK, GROW, EXACT = range(6)
"""What ``run`` stopped for: the goal node; an empty open list; ``max_expansions``; 64 more expansions (check the
time limit); arrays too small for the next expansion; an expansion for the planner's exact collision rule."""
CHECK_EVERY = 64


class Heuristic(NamedTuple):
    """What ``estimate`` reads (``astar._Estimate`` describes the heuristic). ``goal``: x, y, tolerance, scale
    (weight x least cost per metre), straight (1 or 0). ``table_grid``: origin x, y, cell, padded width
    (``table`` empty for none). ``beta_grid``: origin x, y, resolution, row and column offset, padded width
    (``beta`` empty for none)."""

    goal: FloatArray
    table: FloatArray
    table_grid: FloatArray
    beta: FloatArray
    beta_grid: FloatArray


@numba.njit(cache=True)
def estimate(x: FloatArray, y: FloatArray, heuristic: Heuristic) -> FloatArray:
    """The heuristic at map-frame points (n,) ``x``, (n,) ``y``."""
    goal, table, table_grid, beta, beta_grid = heuristic
    gx, gy, tol, scale, straight = goal[0], goal[1], goal[2], goal[3], goal[4] != 0.0
    h = np.zeros(x.size)
    for i in range(x.size):
        v = max(math.hypot(x[i] - gx, y[i] - gy) - tol, 0.0) if straight else 0.0
        if table.size:
            ox, oy, cell, width = table_grid[0], table_grid[1], table_grid[2], int(table_grid[3])
            # On the map the quotients are positive: truncation is the floor ``ObstacleBound.cell_of`` takes.
            v = max(v, table[(int((y[i] - oy) / cell) + 1) * width + int((x[i] - ox) / cell) + 1])
        if beta.size:
            ox, oy, res = beta_grid[0], beta_grid[1], beta_grid[2]
            row = math.floor((y[i] - oy) / res) + int(beta_grid[3])
            col = math.floor((x[i] - ox) / res) + int(beta_grid[4])
            v = v + beta[row * int(beta_grid[5]) + col]
        h[i] = scale * v
    return h


class Lattice(NamedTuple):
    """What the loop needs of the planner, as arrays (numba takes a NamedTuple of them whole). ``box``: xmin,
    xmax, ymin, ymax, 1 / closed-set cell, cells in y, heading bins, bins per radian, reach of the farthest
    primitive end (+ rounding). ``grid``: origin x, y, 1 / resolution and width of the padded traversability
    ``free``; ``slack`` how far a state's samples may reach and stay free; ``px``, ``py`` (primitives, samples)
    and ``reach`` the primitives' collision samples and their farthest one."""

    ends: FloatArray
    costs: FloatArray
    box: FloatArray
    px: FloatArray
    py: FloatArray
    reach: FloatArray
    free: NDArray[np.bool_]
    slack: FloatArray
    grid: FloatArray


class Tree(NamedTuple):
    """The search's nodes and open list (``astar._Nodes`` holds and grows them). ``nodes``: x, y, yaw, g;
    ``links``: closed-set key, parent, primitive; the open list a binary heap of (f, -g, node id) in ``heap_f``,
    ``heap_g``, ``heap_id``; ``counts``: nodes, open-list entries, expansions."""

    nodes: FloatArray
    links: IntArray
    heap_f: FloatArray
    heap_g: FloatArray
    heap_id: IntArray
    counts: IntArray


@numba.njit(cache=True)
def _samples_free(
    x: float, y: float, c: float, s: float, px: FloatArray, py: FloatArray, free: np.ndarray, grid: FloatArray
) -> bool:
    """Whether every collision sample (px, py) of one primitive, placed at (x, y, atan2(s, c)), is in a free cell."""
    ox, oy, inv_res, width = grid[0], grid[1], grid[2], int(grid[3])
    for j in range(px.size):
        wx = x + c * px[j] - s * py[j]
        wy = y + s * px[j] + c * py[j]
        if not free[int((wy - oy) * inv_res) * width + int((wx - ox) * inv_res)]:
            return False
    return True


@numba.njit(cache=True)
def _plain(x: float, y: float, free: np.ndarray, slack: FloatArray, grid: FloatArray) -> tuple[bool, float]:
    """Whether a state's successors take the plain collision rule (its cell traversable), and its slack."""
    here = int((y - grid[1]) * grid[2]) * int(grid[3]) + int((x - grid[0]) * grid[2])
    return slack[here] >= 0.0 or free[here], slack[here]


@numba.njit(cache=True)
def successors(
    x: float, y: float, yaw: float, g: float, check: bool, lattice: Lattice, best: FloatArray
) -> tuple[IntArray, IntArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """The successors of (x, y, yaw) at cost ``g``: each primitive's end on the map, in a closed-set cell unseen or
    held by a costlier state (``best``: 0 unseen, -1 closed), and, with ``check``, collision-free by the plain
    rule (a pose with slack skips the lookups of primitives that stay within it). Primitive indices, cell keys,
    costs, end x, y and yaw."""
    ends, costs, box, px, py, reach, free, slack, grid = lattice
    xmin, xmax, ymin, ymax, inv_cell = box[0], box[1], box[2], box[3], box[4]
    ny, nb, bin_scale, far = int(box[5]), int(box[6]), box[7], box[8]
    two_pi = 2.0 * math.pi
    n = ends.shape[0]
    c, s = math.cos(yaw), math.sin(yaw)
    inner = xmin + far <= x < xmax - far and ymin + far <= y < ymax - far  # every end is on the map
    room = _plain(x, y, free, slack, grid)[1] if check else -1.0
    idx = np.empty(n, dtype=np.int64)
    keys = np.empty(n, dtype=np.int64)
    g2, ex, ey, eyaw = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    count = 0
    for i in range(n):
        e0, e1 = ends[i, 0], ends[i, 1]
        end_x = x + c * e0 - s * e1
        end_y = y + s * e0 + c * e1
        if not inner and not (xmin <= end_x < xmax and ymin <= end_y < ymax):
            continue
        end_yaw = (yaw + ends[i, 2] + math.pi) % two_pi - math.pi
        kb = int(np.rint((end_yaw + math.pi) * bin_scale)) % nb
        key = (int((end_x - xmin) * inv_cell) * ny + int((end_y - ymin) * inv_cell)) * nb + kb
        cost = g + costs[i]
        known = best[key]
        if not (known == 0.0 or cost < known):
            continue
        if check and not (room >= 0.0 and reach[i] <= room) and not _samples_free(x, y, c, s, px[i], py[i], free, grid):
            continue
        idx[count], keys[count], g2[count] = i, key, cost
        ex[count], ey[count], eyaw[count] = end_x, end_y, end_yaw
        count += 1
    return idx[:count], keys[:count], g2[:count], ex[:count], ey[:count], eyaw[:count]


@numba.njit(cache=True)
def _cheapest_per_cell(keys: IntArray, g2: FloatArray, keep: IntArray) -> IntArray:
    """Positions ``keep`` in order of cell key, the cheapest of each cell (the first of equals)."""
    m = keep.size
    order = keep.copy()
    for a in range(1, m):  # insertion sort by (key, cost): stable, and successors are few
        j, item = a, order[a]
        while j > 0 and (
            keys[order[j - 1]] > keys[item] or (keys[order[j - 1]] == keys[item] and g2[order[j - 1]] > g2[item])
        ):
            order[j] = order[j - 1]
            j -= 1
        order[j] = item
    first = np.empty(m, dtype=np.int64)
    count = 0
    for a in range(m):
        if a == 0 or keys[order[a]] != keys[order[a - 1]]:
            first[count] = order[a]
            count += 1
    return first[:count]


@numba.njit(cache=True)
def _less(f: FloatArray, ng: FloatArray, ids: IntArray, a: int, b: int) -> bool:
    """Heap entry ``a`` before ``b``: as ``heapq`` orders (f, -g, node id) tuples."""
    if f[a] != f[b]:
        return f[a] < f[b]
    if ng[a] != ng[b]:
        return ng[a] < ng[b]
    return ids[a] < ids[b]


@numba.njit(cache=True)
def _swap(f: FloatArray, ng: FloatArray, ids: IntArray, a: int, b: int) -> None:
    f[a], f[b] = f[b], f[a]
    ng[a], ng[b] = ng[b], ng[a]
    ids[a], ids[b] = ids[b], ids[a]


@numba.njit(cache=True)
def _heap_push(f: FloatArray, ng: FloatArray, ids: IntArray, size: int, fv: float, ngv: float, node: int) -> None:
    f[size], ng[size], ids[size] = fv, ngv, node
    i = size
    while i > 0:
        parent = (i - 1) >> 1
        if not _less(f, ng, ids, i, parent):
            break
        _swap(f, ng, ids, i, parent)
        i = parent


@numba.njit(cache=True)
def _heap_pop(f: FloatArray, ng: FloatArray, ids: IntArray, size: int) -> int:
    """The smallest entry's node id; the heap then holds ``size - 1`` entries."""
    top = ids[0]
    size -= 1
    f[0], ng[0], ids[0] = f[size], ng[size], ids[size]
    _sift_down(f, ng, ids, size, 0)
    return top


@numba.njit(cache=True)
def _sift_down(f: FloatArray, ng: FloatArray, ids: IntArray, size: int, i: int) -> None:
    """Move entry ``i`` down the heap of ``size`` entries to its place."""
    while True:
        low, left, right = i, 2 * i + 1, 2 * i + 2
        if left < size and _less(f, ng, ids, left, low):
            low = left
        if right < size and _less(f, ng, ids, right, low):
            low = right
        if low == i:
            return
        _swap(f, ng, ids, i, low)
        i = low


@numba.njit(cache=True)
def reweigh(heuristic: Heuristic, tree: Tree) -> None:
    """Give every open-list entry the f of ``heuristic`` (a new weight) and restore the heap."""
    nodes, _, heap_f, heap_g, heap_id, counts = tree
    size = counts[1]
    ids = heap_id[:size]
    h = estimate(nodes[ids, 0], nodes[ids, 1], heuristic)
    for i in range(size):
        heap_f[i] = -heap_g[i] + h[i]
    for i in range(size // 2 - 1, -1, -1):
        _sift_down(heap_f, heap_g, heap_id, size, i)


@numba.njit(cache=True)
def admit(
    parent: int,
    keep: IntArray,
    idx: IntArray,
    keys: IntArray,
    g2: FloatArray,
    ex: FloatArray,
    ey: FloatArray,
    eyaw: FloatArray,
    best: FloatArray,
    heuristic: Heuristic,
    tree: Tree,
) -> None:
    """Add the collision-free successors (positions ``keep`` of ``successors``' arrays) of node ``parent``: the
    cheapest in each cell, in order of cell key, where the heuristic is finite (the grid bound proves some cells
    cannot reach the goal). Their costs enter ``best``, they become nodes (``nodes``: x, y, yaw, g; ``links``:
    key, parent, primitive) and enter the open list."""
    nodes, links, heap_f, heap_g, heap_id, counts = tree
    chosen = _cheapest_per_cell(keys, g2, keep)
    f = g2[chosen] + estimate(ex[chosen], ey[chosen], heuristic)
    for a in range(chosen.size):
        if not np.isfinite(f[a]):
            continue
        j = chosen[a]
        best[keys[j]] = g2[j]
        node = counts[0]
        nodes[node, 0], nodes[node, 1], nodes[node, 2], nodes[node, 3] = ex[j], ey[j], eyaw[j], g2[j]
        links[node, 0], links[node, 1], links[node, 2] = keys[j], parent, idx[j]
        counts[0] += 1
        _heap_push(heap_f, heap_g, heap_id, counts[1], f[a], -g2[j], node)
        counts[1] += 1


@numba.njit(cache=True)
def run(
    pending: int,
    lattice: Lattice,
    best: FloatArray,
    heuristic: Heuristic,
    target: FloatArray,
    tree: Tree,
    closest: FloatArray,
) -> tuple[int, int]:
    """A* from the open list until something in ``GOAL`` ... ``EXACT`` happens; returns it and its node.
    ``pending``: a node popped and counted but not yet expanded (-1: none). ``target``: goal x, y, squared
    tolerance, heading (nan: any), heading tolerance, max expansions. ``counts``: nodes, open-list entries,
    expansions; ``closest``: squared distance, x, y of the expanded state nearest the goal."""
    gx, gy, tol2, goal_yaw, yaw_tol, limit = target[0], target[1], target[2], target[3], target[4], target[5]
    free, slack, grid = lattice.free, lattice.slack, lattice.grid
    nodes, links, heap_f, heap_g, heap_id, counts = tree
    room = lattice.ends.shape[0]
    while True:
        if pending >= 0:
            n = pending
            x, y, yaw = nodes[n, 0], nodes[n, 1], nodes[n, 2]
            if n == 0 or not _plain(x, y, free, slack, grid)[0]:  # node 0 is the plan's start
                return EXACT, n
            if counts[0] + room > nodes.shape[0] or counts[1] + room > heap_f.shape[0]:
                return GROW, n
            idx, keys, g2, ex, ey, eyaw = successors(x, y, yaw, nodes[n, 3], True, lattice, best)
            if idx.size:
                keep = np.arange(idx.size)
                admit(n, keep, idx, keys, g2, ex, ey, eyaw, best, heuristic, tree)
            pending = -1
        if counts[1] == 0:
            return EXHAUSTED, -1
        n = _heap_pop(heap_f, heap_g, heap_id, counts[1])
        counts[1] -= 1
        key = links[n, 0]
        if best[key] < 0.0:
            continue
        best[key] = -1.0
        counts[2] += 1
        x, y, yaw = nodes[n, 0], nodes[n, 1], nodes[n, 2]
        d2 = (x - gx) ** 2 + (y - gy) ** 2
        if d2 < closest[0]:
            closest[0], closest[1], closest[2] = d2, x, y
        if d2 <= tol2 and (
            math.isnan(goal_yaw) or abs((yaw - goal_yaw + math.pi) % (2.0 * math.pi) - math.pi) <= yaw_tol
        ):
            return GOAL, n
        if counts[2] >= limit:
            return LIMIT, n
        pending = n
        if counts[2] % CHECK_EVERY == 0:
            return CHECK, n


@functools.cache
def compile_once() -> None:
    """Compile the loop (or load it from numba's cache) on inputs of the planner's types, once a process, before
    any search starts its clock: compiling takes some 6 s of CPU the first time, which a search's time limit
    must not pay."""
    one, empty = np.zeros(1), np.zeros(0)
    box = np.array([0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0])
    grid = np.array([0.0, 0.0, 1.0, 1.0])
    lattice = Lattice(
        np.zeros((1, 3)), one, box, np.zeros((1, 1)), np.zeros((1, 1)), one, np.ones(1, dtype=np.bool_), one, grid
    )
    heuristic = Heuristic(np.zeros(5), empty, np.zeros(4), empty, np.zeros(6))
    idx, keys, g2, ex, ey, eyaw = successors(0.0, 0.0, 0.0, 0.0, False, lattice, np.zeros(1))
    tree = Tree(
        np.zeros((1, 4)),
        np.zeros((1, 3), dtype=np.int64),
        one,
        one,
        np.zeros(1, dtype=np.int64),
        np.zeros(3, dtype=np.int64),
    )
    admit(0, idx[:0], idx, keys, g2, ex, ey, eyaw, np.zeros(1), heuristic, tree)
    run(-1, lattice, np.zeros(1), heuristic, np.zeros(6), tree, np.zeros(3))
    reweigh(heuristic, tree)
    estimate(one, one, heuristic)
