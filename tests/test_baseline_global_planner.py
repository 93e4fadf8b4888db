"""Normal navigation's global planner: navfn's costs, its cleared start cell, and paths kept off walls."""

from __future__ import annotations

import numpy as np
import pytest
from planning_helpers import distance_to_cells, empty_grid, with_cells

from mplog.baseline.global_planner import GlobalPlanner, NavfnSettings, traversal_costs
from mplog.baseline.local_costmap import INSCRIBED, LETHAL, LocalCostmap
from mplog.errors import ConfigError, PlanningError
from mplog.planning.costmap import Costmap
from mplog.planning.grid_search import grid_astar
from mplog.robot import Robot

JACKAL = Robot.load("jackal")


def _costmap(grid) -> LocalCostmap:
    return LocalCostmap(Costmap.from_grid(grid, JACKAL.footprint_radius), JACKAL.footprint)


def _corridor():
    """A 6 m map with two walls one cell thick, x from -2.5 to 2.5, faces at y = 0.8 and -0.8: a 1.6 m corridor."""
    grid = empty_grid()
    return with_cells(grid, [(r, c) for r in (43, 76) for c in range(10, 110)])


def test_navfn_costs_forbid_inscribed_and_lethal_cells_and_weigh_the_rest():
    costs = np.array([0, 1, 50, 67, 68, 252, INSCRIBED, LETHAL], dtype=np.uint8)
    enter = traversal_costs(costs, NavfnSettings())
    np.testing.assert_array_equal(enter[:6], [50.0, 53.0, 200.0, 251.0, 253.0, 253.0])
    assert np.isinf(enter[6:]).all()
    with pytest.raises(ConfigError):
        NavfnSettings(cost_factor=0.0)


def test_a_start_between_the_inscribed_and_circumscribed_radius_is_planned_from():
    grid = _corridor()
    local = _costmap(grid)
    start, goal = (-1.5, 0.5), (1.5, 0.0)  # 0.30 m from the upper wall: inscribed 0.225 m, circumscribed 0.33 m
    assert distance_to_cells(grid, np.array([start]))[0] == pytest.approx(0.30)
    with pytest.raises(PlanningError, match=r"start .* too close"):
        grid_astar(Costmap.from_grid(grid, JACKAL.footprint_radius), start, goal)  # what the baseline did before
    plan = GlobalPlanner(local, goal).plan(start)
    np.testing.assert_allclose(plan.xy[0], local.grid.center_of(local.grid.cell_of(start)))
    np.testing.assert_allclose(plan.xy[-1], local.grid.center_of(local.grid.cell_of(goal)))
    assert (local.cost_at(plan.xy[1:]) < INSCRIBED).all()
    assert plan.length == pytest.approx(np.hypot(*np.diff(plan.xy, axis=0).T).sum()) and plan.cost > 0


def test_paths_keep_off_walls_where_the_corridor_allows():
    """The cost, not only the length: along a 1.6 m corridor the path leaves the wall it started near and runs
    where nothing is inflated (0.55 m from both walls), though hugging the wall would be as short."""
    grid = _corridor()
    local = _costmap(grid)
    plan = GlobalPlanner(local, (2.0, 0.45)).plan((-2.0, 0.45))
    middle = plan.xy[np.abs(plan.xy[:, 0]) < 1.0]
    assert len(middle) > 30 and (local.cost_at(middle) == 0).all()
    assert (distance_to_cells(grid, middle) >= 0.55 - 0.05).all()


def test_no_plan_within_the_inscribed_radius_nor_to_a_blocked_goal():
    local = _costmap(_corridor())
    with pytest.raises(PlanningError, match=r"no path from \(-1.50, 0.65\).*inscribed radius \(0.225 m\)"):
        GlobalPlanner(local, (1.5, 0.0)).plan((-1.5, 0.65))  # 0.15 m from the wall: every neighbour is inscribed
    with pytest.raises(PlanningError, match=r"goal \(1.50, 0.70\) is inside an obstacle or within"):
        GlobalPlanner(local, (1.5, 0.7))
    with pytest.raises(PlanningError, match="off the map"):
        GlobalPlanner(local, (1.5, 0.0)).plan((9.0, 0.0))
