"""The same queries through OMPL (``pip install ompl``, the optional ``bench`` extra), for ``mplog bench plan --peers``.

OMPL plans in a Reeds-Shepp space (turning radius ``TURNING_RADIUS``, forwards and backwards, as a skid steer
that must not turn on the spot would) on the same inflated costmap: a state is valid where the robot's centre
may stand (``Costmap.is_traversable``, radius plus margin), motions are checked every costmap cell (0.05 m)
by OMPL's discrete motion validator. The goal is the goal point with the heading of the straight line from
the start, reached within the same 0.25 m (OMPL's Reeds-Shepp distance, heading included: a stricter goal
than mplog's). RRTConnect runs to its first solution, BIT* to its first and for 1 s; times are CPU time of
this process (OMPL calls back into Python for every validity check, as mplog's planner runs in Python).
Every OMPL path is then checked with mplog's exact rule (samples every ``Costmap.sample_spacing`` in
traversable cells) and against the obstacles themselves (the disk touches one).
"""

from __future__ import annotations

import importlib.metadata
import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from mplog.planning.costmap import Costmap

TURNING_RADIUS = 0.4
"""Metres; OMPL's Reeds-Shepp cars turn no tighter."""
BIT_STAR_SECONDS = 1.0


def compare_with_ompl(map_name: str, costmap: Costmap, queries: Sequence[Any], mine: Sequence[Any]) -> dict:
    """One row per map: medians of mplog (``mine``: the designed library's results on ``queries``) and of OMPL's
    planners, the ratio of the times, and how many OMPL paths fail mplog's check or touch an obstacle."""
    row: dict[str, Any] = {"map": map_name, "pairs": len(queries)}
    ok = [r for r in mine if math.isfinite(r.cost)]
    row["mplog_ms"] = float(np.median([r.cpu_ms for r in mine])) if mine else float("nan")
    row["mplog_length"] = float(np.median([r.length for r in ok])) if ok else float("nan")
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError:
        row["ompl"] = "absent (pip install ompl, or mplog[bench])"
        return row
    ou.setLogLevel(ou.LOG_NONE)
    space = ob.ReedsSheppStateSpace(TURNING_RADIUS)
    xmin, xmax, ymin, ymax = costmap.grid.extent
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, xmin)
    bounds.setHigh(0, xmax)
    bounds.setLow(1, ymin)
    bounds.setHigh(1, ymax)
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(lambda s: bool(costmap.is_traversable((s.getX(), s.getY()))))
    info = setup.getSpaceInformation()
    info.setStateValidityCheckingResolution(costmap.resolution / space.getMaximumExtent())
    runs: dict[str, list[tuple[float, float, bool, bool]]] = {"rrtconnect": [], "bitstar_first": [], "bitstar_1s": []}
    for q in queries:
        start, goal = space.allocState(), space.allocState()
        start.setX(q.start[0])
        start.setY(q.start[1])
        start.setYaw(q.start[2])
        goal.setX(q.goal[0])
        goal.setY(q.goal[1])
        goal.setYaw(math.atan2(q.goal[1] - q.start[1], q.goal[0] - q.start[0]))
        for name, planner, seconds in (
            ("rrtconnect", og.RRTConnect, 5.0),
            ("bitstar_first", og.BITstar, 5.0),
            ("bitstar_1s", og.BITstar, BIT_STAR_SECONDS),
        ):
            setup.clear()
            setup.setStartAndGoalStates(start, goal, 0.25)
            objective = ob.PathLengthOptimizationObjective(info)
            # A first solution satisfies an infinite threshold; none satisfies zero, so BIT* uses its whole second.
            objective.setCostThreshold(ob.Cost(math.inf if name != "bitstar_1s" else 0.0))
            setup.setOptimizationObjective(objective)
            setup.setPlanner(planner(info))
            c0 = time.process_time()
            solved = setup.solve(seconds)
            cpu = 1e3 * (time.process_time() - c0)
            if not (solved and setup.haveExactSolutionPath()):
                runs[name].append((cpu, math.nan, False, False))
                continue
            path = setup.getSolutionPath()
            length = path.length()
            path.interpolate(max(2, math.ceil(length / costmap.sample_spacing) + 1))
            xy = np.array([[path.getState(i).getX(), path.getState(i).getY()] for i in range(path.getStateCount())])
            off_margin = not bool(costmap.is_traversable(xy).all())
            touches = bool((costmap.obstacle_distance(xy) < costmap.robot_radius).any())
            runs[name].append((cpu, length, off_margin, touches))
    row["ompl"] = f"ompl {importlib.metadata.version('ompl')}"
    for name, rs in runs.items():
        lengths = [r[1] for r in rs if math.isfinite(r[1])]
        row[f"{name}_ms"] = float(np.median([r[0] for r in rs]))
        row[f"{name}_length"] = float(np.median(lengths)) if lengths else math.nan
        row[f"{name}_solved"] = len(lengths)
        row[f"{name}_off_margin"] = sum(r[2] for r in rs)
        row[f"{name}_touching"] = sum(r[3] for r in rs)
    return row
