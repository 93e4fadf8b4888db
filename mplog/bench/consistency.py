"""Where the CCDMP thresholds come from: how far a healthy robot's motions land from their primitives.

A healthy robot replaying a healthy library's primitives does not land exactly where each exemplar did
when it was recorded: the exemplar was observed at whatever speed the robot had then, the replay starts
at whatever speed the previous primitive left, and localization was not perfect. ``measure_errors``
plans between random free poses of a world with a library and replays every plan open loop on the
(healthy) simulated robot; each step's motion error is what CCDMP must accept. A plan's steps from its
first collision on are left out (open loop drifts into obstacles on long plans, and a robot against a wall
says nothing about its primitives). The thresholds are a high
percentile of that distribution times a margin (``mplog bench consistency``, ``consistency_bench``, prints it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from mplog.adapt.verify import verify_plan
from mplog.bench.record import Measured
from mplog.errors import PlanningError
from mplog.geometry import FloatArray
from mplog.planning.astar import MotionPlanner, PlannerSettings
from mplog.planning.costmap import Costmap
from mplog.primitives.library import Library
from mplog.sim.faults import Faults
from mplog.sim.run_result import NavigationTask
from mplog.world import World


@dataclass(frozen=True)
class StepErrors:
    """Motion errors of replayed plan steps: metres and radians, and whether the step started from rest."""

    xy: FloatArray
    yaw: FloatArray
    first: np.ndarray
    """True for the first step of a plan (the robot starts at rest)."""
    cluster: np.ndarray
    plans: int
    distances_to_goal: FloatArray
    """Where each replayed plan came to rest, metres from its goal."""

    def percentile(self, q: float, which: str = "all") -> tuple[float, float]:
        """The ``q``-th percentile of the position and heading errors of ``all``, ``first`` or ``chained`` steps."""
        keep = {"all": np.ones_like(self.first), "first": self.first, "chained": ~self.first}[which]
        if not keep.any():
            return float("nan"), float("nan")
        return float(np.percentile(self.xy[keep], q)), float(np.percentile(self.yaw[keep], q))


def random_pairs(costmap: Costmap, count: int, min_distance: float, rng: np.random.Generator) -> list[FloatArray]:
    """``count`` start poses (x, y, yaw) and goals (x, y) on traversable cells, at least ``min_distance`` apart."""
    free = np.argwhere(costmap.traversable)
    centres = costmap.grid.center_of(free)
    pairs: list[FloatArray] = []
    for _ in range(100 * count):
        if len(pairs) == count:
            break
        a, b = centres[rng.integers(len(centres), size=2)]
        if np.hypot(*(b - a)) >= min_distance:
            pairs.append(np.array([a[0], a[1], rng.uniform(-np.pi, np.pi), b[0], b[1]]))
    return pairs


def measure_errors(
    library: Library,
    world: World,
    pairs: int = 30,
    seed: int = 0,
    faults: Faults | None = None,
    settings: PlannerSettings | None = None,
    on_progress: Callable[[int], None] | None = None,
) -> StepErrors:
    """Plan between ``pairs`` random start/goal pairs of ``world`` and replay each plan open loop."""
    robot = library.robot
    costmap = Costmap.from_world(world, robot.footprint_radius)
    planner = MotionPlanner(library.enabled_exemplars(), costmap, settings)
    rng = np.random.default_rng(seed)
    xy, yaw, first, cluster, distances, plans = [], [], [], [], [], 0
    for request in random_pairs(costmap, pairs, 2.0, rng):
        try:
            plan = planner.plan(request[:3], request[3:])
        except PlanningError:
            continue
        task = NavigationTask(world, robot, goal=plan.goal[:2], start=tuple(plan.start), faults=faults or Faults())
        checked = verify_plan(plan, task)
        plans += 1
        distances.append(checked.run.distance_to_goal)
        for step in checked.steps:
            if step.collided:
                break  # open loop drifts into obstacles on long plans; what follows says nothing about motions
            xy.append(step.motion_error[0])
            yaw.append(step.motion_error[1])
            first.append(step.index == 0)
            cluster.append(step.cluster_id)
        if on_progress is not None:
            on_progress(1)
    return StepErrors(
        np.array(xy), np.array(yaw), np.array(first, dtype=bool), np.array(cluster), plans, np.array(distances)
    )


def consistency_bench(library: Library, library_name: str, worlds: str, pairs: int, seed: int) -> Measured:
    """``mplog bench consistency``: ``measure_errors`` in each of the comma-separated ``worlds``, the error
    percentiles of all, first and chained steps, and the thresholds they give (``PERCENTILE``, rounded up)."""
    from mplog.adapt.consistency import PERCENTILE
    from mplog.progress import task

    names = [w.strip() for w in worlds.split(",") if w.strip()]
    measured = []
    with task("bench consistency (plans)", total=pairs * len(names)) as advance:
        for name in names:
            measured.append(measure_errors(library, World.load(name), pairs=pairs, seed=seed, on_progress=advance))
    errors = StepErrors(
        np.concatenate([m.xy for m in measured]),
        np.concatenate([m.yaw for m in measured]),
        np.concatenate([m.first for m in measured]),
        np.concatenate([m.cluster for m in measured]),
        sum(m.plans for m in measured),
        np.concatenate([m.distances_to_goal for m in measured]),
    )
    lines = [
        f"{errors.plans} plans, {len(errors.xy)} steps replayed open loop on the healthy robot ({worlds})",
        "steps     percentile  xy m    yaw rad",
    ]
    table = []
    for which in ("all", "first", "chained"):
        for q in (50.0, 90.0, 95.0, 99.0, 100.0):
            xy, yaw = errors.percentile(q, which)
            table.append({"steps": which, "percentile": q, "xy": xy, "yaw": yaw})
            lines.append(f"{which:8s}  {q:10g}  {xy:6.3f}  {yaw:7.3f}")
    xy, yaw = errors.percentile(PERCENTILE)
    xy_t, yaw_t = np.ceil(xy * 100) / 100, np.ceil(yaw * 100) / 100
    failing = float(np.mean((errors.xy > xy_t) | (errors.yaw > yaw_t)))
    lines.append(
        f"consistency: {PERCENTILE:g}th percentile {xy:.3f} m, {yaw:.3f} rad -> thresholds {xy_t:.2f} m, "
        f"{yaw_t:.2f} rad (rounded up); {failing:.1%} of these healthy steps fail them; plans came to rest a median "
        f"{np.median(errors.distances_to_goal):.2f} m from their goals"
    )
    body = {"library": library_name, "worlds": names, "pairs": pairs, "seed": seed, "plans": errors.plans}
    body |= {"steps": len(errors.xy), "percentiles": table, "threshold_percentile": PERCENTILE}
    body |= {"thresholds": {"xy": xy_t, "yaw": yaw_t}, "failing": failing}
    return Measured("consistency", 1, lines, body)


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench consistency``: the percentile the thresholds come from."""
    q = doc["threshold_percentile"]
    row = next(r for r in doc["percentiles"] if r["steps"] == "all" and r["percentile"] == q)
    return (
        f"p{q:g} {row['xy']:.3f} m, {row['yaw']:.3f} rad over {doc['steps']} steps of {doc['plans']} plans "
        f"-> thresholds {doc['thresholds']['xy']:.2f} m, {doc['thresholds']['yaw']:.2f} rad"
    )
