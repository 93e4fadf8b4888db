"""Recorded plans of the motion-primitive A*, to prove a faster planner plans exactly the same.

``cases()`` is a seeded set of queries on the lab, open and warehouse worlds, with the designed and a learned
library, with and without a penalty grid, and with each heuristic. ``python tests/plan_regression.py RECORD``
plans them and writes what came out (step cluster ids, cost to the last bit, expansions, or the error) to
``tests/data/plan_regression.json``; ``tests/test_plan_regression.py`` plans them again and compares. Re-record
only on purpose, when a change is meant to change plans, and say so in the commit. ``TIME`` prints the CPU time
per expansion over the same cases (the planner's micro benchmark).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mplog.bench.plan import kinematic_library, learned_library, random_queries
from mplog.errors import PlanningError
from mplog.planning.astar import MotionPlanner, PlannerSettings
from mplog.planning.costmap import Costmap
from mplog.planning.penalty import PenaltyGrid
from mplog.robot import Robot
from mplog.world import World

RECORDED = Path(__file__).parent / "data" / "plan_regression.json"
QUERIES_PER_MAP = 3


@dataclass(frozen=True)
class Case:
    name: str
    planner: MotionPlanner
    start: tuple[float, float, float]
    goal: tuple[float, ...]
    penalty: PenaltyGrid | None


def cases() -> Iterator[Case]:
    """Every recorded query, with its planner (built once per map, library and settings)."""
    radius = Robot.load("jackal").footprint_radius
    libraries = {"designed": kinematic_library(40), "learned": learned_library(40)}
    unclocked = {"time_limit": 1e9}  # bounded by expansions only, so a loaded machine plans the same
    variants = {
        "grid": PlannerSettings(max_expansions=8000, **unclocked),
        "euclidean": PlannerSettings(heuristic="euclidean", max_expansions=8000, **unclocked),
        "weight1": PlannerSettings(heuristic_weight=1.0, max_expansions=8000, **unclocked),
        "none": PlannerSettings(heuristic="none", max_expansions=1000, **unclocked),  # Dijkstra: the first query only
    }
    for seed, (world_name, apart) in enumerate((("lab", (2.5, 4.5)), ("open", (2.5, 6.0)), ("warehouse", (2.5, 6.0)))):
        costmap = Costmap.from_world(World.load(world_name), radius)
        queries = random_queries(costmap, QUERIES_PER_MAP, apart, seed=seed, clear=0.3)
        penalty = PenaltyGrid.covering(costmap.grid)
        for q in queries[:2]:  # failures halfway along two of the routes
            penalty.add_failure(((q.start[0] + q.goal[0]) / 2, (q.start[1] + q.goal[1]) / 2))
        empty = PenaltyGrid.covering(costmap.grid)
        near_wall = _escaping_start(costmap, seed)
        for lib_name, lib in libraries.items():
            for variant, settings in variants.items():
                planner = MotionPlanner(lib, costmap, settings)
                for i, q in enumerate(queries[:1] if variant == "none" else queries):
                    goal = q.goal if i % 2 == 0 else (*q.goal, q.start[2])  # every other one with a heading
                    base = f"{world_name}/{lib_name}/{variant}/{i}"
                    yield Case(base, planner, q.start, goal, None)
                    if variant == "grid":
                        yield Case(base + "/penalty", planner, q.start, goal, penalty)
                        yield Case(base + "/empty-penalty", planner, q.start, goal, empty)
                if variant == "grid":  # from inside the margin, by the escape rule
                    yield Case(f"{world_name}/{lib_name}/grid/escape", planner, near_wall, queries[0].goal, None)


def _escaping_start(costmap: Costmap, seed: int) -> tuple[float, float, float]:
    """A seeded pose inside the costmap's margin but clear enough of obstacles to be planned from."""
    rng = np.random.default_rng(seed)
    xmin, xmax, ymin, ymax = costmap.grid.extent
    while True:
        xy = rng.uniform((xmin, ymin), (xmax, ymax))
        d = float(costmap.obstacle_distance(xy))
        if costmap.start_clearance + 0.01 < d < costmap.required_clearance - 0.02:
            return float(xy[0]), float(xy[1]), float(rng.uniform(-np.pi, np.pi))


def outcome(case: Case) -> dict:
    """What planning the case gives: the step cluster ids, the cost (exact, as a hex float) and the expansions,
    or the error's message."""
    try:
        plan = case.planner.plan(case.start, case.goal, penalty=case.penalty)
    except PlanningError as exc:
        return {"error": str(exc)}
    return {"steps": [s.cluster_id for s in plan.steps], "cost": plan.cost.hex(), "expansions": plan.expansions}


def time_per_expansion() -> None:
    """CPU microseconds per expansion over every recorded case (heuristic tables included), median of three runs."""
    import time

    all_cases = list(cases())
    for c in all_cases:  # build every corner field once, as a replanning navigator has them
        outcome(c)
    runs = []
    for _ in range(3):
        c0, total = time.process_time(), 0
        for c in all_cases:
            try:
                total += c.planner.plan(c.start, c.goal, penalty=c.penalty).expansions
            except PlanningError as exc:
                total += int(str(exc).split("stopped after ")[1].split()[0]) if "stopped after" in str(exc) else 0
        runs.append(1e6 * (time.process_time() - c0) / total)
    median = sorted(runs)[1]
    print(f"{median:.1f} us per expansion (CPU, median of 3 runs of {len(all_cases)} plans, {total:,} expansions)")


def record() -> None:
    RECORDED.parent.mkdir(exist_ok=True)
    result = {case.name: outcome(case) for case in cases()}
    RECORDED.write_text(json.dumps(result, indent=1) + "\n")
    print(f"recorded {len(result)} plans in {RECORDED}")


if __name__ == "__main__":
    if sys.argv[1:] == ["RECORD"]:
        record()
    elif sys.argv[1:] == ["TIME"]:
        time_per_expansion()
    else:
        sys.exit("usage: python tests/plan_regression.py RECORD (overwrites the recorded plans) | TIME")
