"""The 8-connected grid A* and the distance field on the same costmap."""

from __future__ import annotations

import math

import numpy as np
import pytest
from planning_helpers import empty_grid, with_cells

from mplog.errors import PlanningError
from mplog.planning.costmap import Costmap
from mplog.planning.grid_search import cost_field, follow, grid_astar
from mplog.planning.heuristic import ObstacleBound


@pytest.fixture(scope="module")
def costmap() -> Costmap:
    grid = empty_grid(size=5.0, resolution=0.05, origin=(-2.5, -2.5))
    return Costmap.from_grid(with_cells(grid, [(r, 50) for r in range(20, 80)]), 0.3)


def test_grid_astar_finds_a_shortest_traversable_path(costmap):
    path = grid_astar(costmap, (-1.5, 0.0), (1.5, 0.0))
    assert costmap.is_traversable(path.xy).all()
    steps = np.abs(np.diff(costmap.grid.cell_of(path.xy), axis=0))
    assert steps.max() == 1 and steps.sum(axis=1).min() >= 1
    assert path.length == pytest.approx(np.hypot(*np.diff(path.xy, axis=0).T).sum())
    assert path.length > 3.0 and path.expansions > 0
    # The planner's obstacle-aware bound from the start never exceeds this path (from cell centre to cell
    # centre, a curve in free space), and it sees the wall: more than the straight line, 3 m.
    bound = ObstacleBound(costmap, 0.2)
    table = bound.table(np.array([1.5, 0.0]), 0.0)
    row, col = bound.cell_of(path.xy[:1])
    assert 3.0 < table[row[0], col[0]] <= path.length


def test_grid_astar_errors(costmap):
    with pytest.raises(PlanningError, match=r"goal .* is inside an obstacle"):
        grid_astar(costmap, (-1.5, 0.0), (0.0, 0.0))
    closed = Costmap.from_grid(with_cells(costmap.grid, [(r, 50) for r in range(100)]), 0.3)
    with pytest.raises(PlanningError, match="no path of free cells"):
        grid_astar(closed, (-1.5, 0.0), (1.5, 0.0))


def test_cost_field_with_unit_costs_is_the_octile_distance_in_cells():
    enter = np.ones((30, 30))
    field, following = cost_field(enter, (10, 12))
    assert field[10, 12] == 0.0 and following[10, 12] < 0
    assert field[10, 20] == pytest.approx(8.0)
    assert field[13, 19] == pytest.approx(3 * math.sqrt(2) + 4)
    cells = follow(following, (13, 19))
    assert tuple(cells[0]) == (13, 19) and tuple(cells[-1]) == (10, 12)
    assert np.abs(np.diff(cells, axis=0)).max() == 1


def test_cost_field_weighs_the_cells_entered_and_leaves_a_blocked_start():
    enter = np.ones((20, 20))
    enter[5:15, 10] = 100.0  # an expensive band: going round its end is cheaper than crossing it
    enter[18, 2] = np.inf  # a blocked cell that paths may leave but never enter
    field, following = cost_field(enter, (10, 15))
    cells = follow(following, (10, 5))
    assert not ((cells[:, 1] == 10) & (cells[:, 0] >= 5) & (cells[:, 0] < 15)).any()
    steps = np.hypot(*np.diff(cells, axis=0).T)
    assert field[10, 5] == pytest.approx(float((steps * enter[cells[1:, 0], cells[1:, 1]]).sum()))
    assert np.isfinite(field[18, 2]) and not (follow(following, (18, 2))[1:] == (18, 2)).all(axis=1).any()
    walled = enter.copy()
    walled[17:20, 1:4] = np.inf
    walled[18, 2] = 1.0
    assert np.isinf(cost_field(walled, (10, 15))[0][18, 2])  # every neighbour blocked: no way out


def test_cost_field_does_not_cut_corners():
    enter = np.ones((3, 3))
    enter[0, 1] = enter[1, 0] = np.inf  # two blocked cells meeting at a corner
    field, _ = cost_field(enter, (0, 0))
    assert np.isinf(field[1, 1])  # the diagonal between them is not a way
