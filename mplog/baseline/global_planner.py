"""move_base's global planner, as navfn (its default) plans on costmap_2d's costs.

What navfn does (navfn/navfn.h, NavFn::setCostmap, NavfnROS::makePlan): it turns each costmap cell's cost
``c`` into a traversal cost, ``COST_NEUTRAL + COST_FACTOR * c`` = 50 + 3c (at most 253) for ``c`` below the
inscribed cost 253, and forbids inscribed and lethal cells; it clears the robot's own cell first ("we know it
can't be an obstacle"); it spreads a potential (the cost-weighted distance) between the robot's cell and the
goal and follows its gradient; the plan's last pose is the goal itself. So a robot whose centre is closer to
an obstacle than the circumscribed radius but farther than the inscribed one (high cost, still passable) is
planned for, along paths kept off obstacles by the cost, not refused. global_planner's defaults (neutral 50,
factor 3, inscribed and lethal cells forbidden, the start cell cleared) give the same costs.

Modelled here: those costs and the start clearing, over the whole static ground-truth costmap
(``LocalCostmap.costs``; nothing is unknown there). The potential is the least cost of an 8-connected path
that does not cut corners (``mplog.planning.grid_search.cost_field``), where navfn interpolates a 4-connected
wave, and the plan is the cells of that path, where navfn descends the gradient at half a cell. The map is
static and the goal fixed for a run, so the potential is computed once, from the goal, and every replan reads
the path from wherever the robot is.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from mplog.baseline.local_costmap import INSCRIBED, LocalCostmap
from mplog.errors import ConfigError, PlanningError
from mplog.geometry import FloatArray
from mplog.planning.grid_search import cost_field, follow


@dataclass(frozen=True)
class NavfnSettings:
    """navfn's cost translation constants (navfn.h; global_planner's neutral_cost and cost_factor defaults)."""

    neutral_cost: float = 50.0
    cost_factor: float = 3.0
    max_cost: float = 253.0
    """The most a passable cell costs (COST_OBS - 1)."""

    def __post_init__(self) -> None:
        for name in ("neutral_cost", "cost_factor", "max_cost"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"global planner setting {name} must be a positive number, got {value}")


@dataclass(frozen=True)
class GlobalPlan:
    xy: FloatArray
    """(N, 2) map-frame centres of the cells from the robot's cell to the goal's."""
    length: float
    """Metres along the cells' centres."""
    cost: float
    """navfn's potential at the robot's cell: traversal costs summed over the cells entered, per cell of step."""
    planning_time: float
    """Seconds this plan took (reading the path; the potential is computed once per goal)."""


def traversal_costs(costs: ArrayLike, settings: NavfnSettings) -> FloatArray:
    """navfn's traversal cost of every cell from costmap_2d costs; inf where the planner may not go."""
    c = np.asarray(costs, dtype=float)
    passable = np.minimum(settings.neutral_cost + settings.cost_factor * c, settings.max_cost)
    return np.where(c < INSCRIBED, passable, np.inf)


class GlobalPlanner:
    """Plans to one goal on a static costmap: the potential once, then a path from any robot position."""

    def __init__(self, costmap: LocalCostmap, goal: ArrayLike, settings: NavfnSettings | None = None) -> None:
        self.costmap = costmap
        self.settings = settings or NavfnSettings()
        self.goal = np.asarray(goal, dtype=float).reshape(2)
        grid = costmap.grid
        gx, gy = self.goal
        if not bool(grid.contains(self.goal)):
            raise PlanningError(f"global planner: goal ({gx:.2f}, {gy:.2f}) is off the map")
        self._enter = traversal_costs(costmap.costs, self.settings)
        row, col = grid.cell_of(self.goal)
        goal_rc = (int(row), int(col))
        if not np.isfinite(self._enter[goal_rc]):
            raise PlanningError(
                f"global planner: goal ({gx:.2f}, {gy:.2f}) is inside an obstacle or within the robot's inscribed "
                f"radius ({costmap.inscribed_radius:.3f} m) of one"
            )
        t0 = time.perf_counter()
        self.potential, self._following = cost_field(self._enter, goal_rc)
        self.potential_time = time.perf_counter() - t0
        """Seconds the potential took."""

    def plan(self, start: ArrayLike) -> GlobalPlan:
        """The path from the robot's cell (cleared, whatever its cost) to the goal's; ``PlanningError`` if none."""
        t0 = time.perf_counter()
        xy = np.asarray(start, dtype=float).reshape(-1)[:2]
        grid = self.costmap.grid
        if not bool(grid.contains(xy)):
            raise PlanningError(f"global planner: start ({xy[0]:.2f}, {xy[1]:.2f}) is off the map")
        row, col = grid.cell_of(xy)
        start_rc = (int(row), int(col))
        cost = float(self.potential[start_rc])
        if not math.isfinite(cost):
            raise PlanningError(
                f"global planner: no path from ({xy[0]:.2f}, {xy[1]:.2f}) to the goal: every way out passes within "
                f"the robot's inscribed radius ({self.costmap.inscribed_radius:.3f} m) of an obstacle"
            )
        centres = grid.center_of(follow(self._following, start_rc))
        length = float(np.hypot(*np.diff(centres, axis=0).T).sum())
        return GlobalPlan(centres, length, cost, time.perf_counter() - t0)
