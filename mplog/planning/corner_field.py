"""The corner field: shortest paths between the corners of a grid of open and closed cells, a lower bound on the
length of any curve through the open cells (the motion-primitive planner's obstacle-aware heuristic,
``mplog.planning.heuristic``).

A step runs along a cell side that borders an open cell, across the diagonal of an open cell, or as a long
move of (2, 1) or (3, 1) cells (and their turns and mirror images) across the row of open cells it crosses:
every step lies inside the union of the open cells (closed squares). That makes the field a lower bound by
construction. A shortest curve in that union between two corners is a polyline turning only at corners, and
each of its straight pieces, of offset (a, b) cells with 0 <= b <= a (other octants by symmetry), is followed
inside the cells it crosses by the staircase of sides and diagonals through the corners (i, floor(i b / a)).
Where b / a <= 1/2 each diagonal of it has one or two sides just before it (two or more where b / a <= 1/3),
and where b / a > 1/2 each side a diagonal just after it; a diagonal with its two sides, or a side with its
diagonal, crosses the same cells as one (3, 1) or (2, 1) move. Merged so, the staircase is the shortest path of
such steps for that offset, at most ``CORNER_FIELD_OVERSTATEMENT`` longer than the piece. So
``field / CORNER_FIELD_OVERSTATEMENT`` never exceeds the length of a curve in the open cells between corners.

Dijkstra runs compiled over the implicit graph (numba, as the planner's loop): on a 100 m x 60 m warehouse at
0.2 m cells (150,000 corners) scipy's sparse Dijkstra took 0.15 to 0.23 s with the graph's construction, as much
as a whole plan should take.
"""

from __future__ import annotations

import functools
import math

import numba
import numpy as np
from numpy.typing import NDArray

from mplog.geometry import FloatArray

CORNER_FIELD_OVERSTATEMENT = math.sqrt(20.0 - 6.0 * math.sqrt(10.0))
"""The most a path of the field's steps exceeds the straight line it stands for: 1.31%, at 9.2 and 35.8 degrees
from a side (sides and diagonals alone exceed it by up to 8.24%, at 22.5 degrees)."""


def _steps() -> tuple[NDArray[np.int64], FloatArray, NDArray[np.int64], NDArray[np.bool_]]:
    """The field's steps from a corner (r, c): (dr, dc), length in cells, the cells (row, column offsets from the
    corner, up to three, padded with the first) it needs open, and whether one of them suffices (a side) or all."""
    steps: list[tuple[int, int]] = [(0, 1), (0, -1), (1, 0), (-1, 0)]
    steps += [(dr, dc) for dr in (1, -1) for dc in (1, -1)]
    steps += [(dr * a, dc * b) for a, b in ((1, 2), (2, 1), (1, 3), (3, 1)) for dr in (1, -1) for dc in (1, -1)]
    moves = np.array(steps, dtype=np.int64)
    cells = np.zeros((len(steps), 3, 2), dtype=np.int64)
    either = np.zeros(len(steps), dtype=np.bool_)
    for i, (dr, dc) in enumerate(steps):
        if dr == 0:  # the side to (r, c + dc) borders the cells below and above it
            found = [(-1, min(dc, 0)), (0, min(dc, 0))]
            either[i] = True
        elif dc == 0:
            found = [(min(dr, 0), -1), (min(dr, 0), 0)]
            either[i] = True
        else:  # the cells between the corners, in the row or column the move crosses
            r0, c0 = min(dr, 0), min(dc, 0)
            found = [(r0 + j, c0) for j in range(abs(dr))] if abs(dr) > 1 else [(r0, c0 + j) for j in range(abs(dc))]
        cells[i] = (found + [found[0]] * 3)[:3]
    return moves, np.hypot(moves[:, 0], moves[:, 1]), cells, either


_MOVES, _LENGTHS, _CELLS, _EITHER = _steps()


def corner_field(open_cells: NDArray[np.bool_], sources: NDArray[np.bool_], cell: float) -> FloatArray:
    """(rows + 1, cols + 1) metres along the field's steps (cells of side ``cell``) from every corner to the
    nearest corner marked in ``sources``; inf where none can be reached."""
    field = np.full(sources.shape, np.inf)
    _dijkstra(np.ascontiguousarray(open_cells, dtype=np.bool_), np.flatnonzero(sources), field.reshape(-1),
              _MOVES, _LENGTHS * cell, _CELLS, _EITHER)  # fmt: skip
    return field


@functools.cache
def compile_once() -> None:
    """Compile the field's Dijkstra (or load it from numba's cache) once a process, before a search starts its
    clock (as ``expansion.compile_once``)."""
    corner_field(np.ones((1, 1), dtype=np.bool_), np.ones((2, 2), dtype=np.bool_), 1.0)


@numba.njit(cache=True)
def _is_open(open_cells: NDArray[np.bool_], r: int, c: int) -> bool:
    return 0 <= r < open_cells.shape[0] and 0 <= c < open_cells.shape[1] and open_cells[r, c]


@numba.njit(cache=True)
def _dijkstra(
    open_cells: NDArray[np.bool_],
    sources: NDArray[np.int64],
    field: FloatArray,
    moves: NDArray[np.int64],
    lengths: FloatArray,
    cells: NDArray[np.int64],
    either: NDArray[np.bool_],
) -> None:
    """Dijkstra from ``sources`` (flat corner indices) into ``field`` (flat, inf), over a binary heap of (distance,
    corner) with stale entries skipped."""
    width = open_cells.shape[1] + 1
    height = open_cells.shape[0] + 1
    heap_d = np.empty(max(16, 4 * sources.size))
    heap_n = np.empty(heap_d.size, dtype=np.int64)
    size = 0
    for s in sources:
        field[s] = 0.0
        heap_d[size], heap_n[size] = 0.0, s
        size += 1  # all zero: already a heap
    while size:
        d, node = heap_d[0], heap_n[0]
        size -= 1
        _sift_down(heap_d, heap_n, size, heap_d[size], heap_n[size])
        if d > field[node]:
            continue
        r, c = node // width, node % width
        for m in range(moves.shape[0]):
            tr, tc = r + moves[m, 0], c + moves[m, 1]
            if not (0 <= tr < height and 0 <= tc < width):
                continue
            nd = d + lengths[m]
            target = tr * width + tc
            if nd >= field[target]:
                continue
            passable = not either[m]
            for j in range(3):
                here = _is_open(open_cells, r + cells[m, j, 0], c + cells[m, j, 1])
                if either[m] and here:
                    passable = True
                    break
                if not either[m] and not here:
                    passable = False
                    break
            if not passable:
                continue
            field[target] = nd
            if size == heap_d.size:
                heap_d = np.concatenate((heap_d, np.empty(size)))
                heap_n = np.concatenate((heap_n, np.empty(size, dtype=np.int64)))
            _sift_up(heap_d, heap_n, size, nd, target)
            size += 1


@numba.njit(cache=True)
def _sift_up(heap_d: FloatArray, heap_n: NDArray[np.int64], i: int, d: float, node: int) -> None:
    """Put (d, node) at position ``i`` (the end) and move it up to its place."""
    while i > 0:
        parent = (i - 1) >> 1
        if heap_d[parent] <= d:
            break
        heap_d[i], heap_n[i] = heap_d[parent], heap_n[parent]
        i = parent
    heap_d[i], heap_n[i] = d, node


@numba.njit(cache=True)
def _sift_down(heap_d: FloatArray, heap_n: NDArray[np.int64], size: int, d: float, node: int) -> None:
    """Put (d, node), the old last entry, at the root of a heap of ``size`` entries and move it down to its place."""
    if size == 0:
        return
    i = 0
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and heap_d[child + 1] < heap_d[child]:
            child += 1
        if heap_d[child] >= d:
            break
        heap_d[i], heap_n[i] = heap_d[child], heap_n[child]
        i = child
    heap_d[i], heap_n[i] = d, node
