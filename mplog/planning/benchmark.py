"""``mplog bench plan``: how fast the motion-primitive A* plans, beside an 8-connected grid A* on one costmap.

Workloads: the lab goals (3, 2) and (3, -2) from the origin and a cross-map goal in ``open``; then the
lab (3, 2) goal with libraries of 10, 40 and 160 primitives; then cross-map goals on 10, 20 and 50 m
maps strewn with obstacles (a seeded layout, as dense as the lab); and replanning from every step of the
lab plan, which must fit between two primitives of execution. Times are medians over repeats, in wall
time and in CPU time of this process (the machine may be shared). The libraries are designed ones
(forward kinematics of the unicycle) unless a library file is given for the other workloads.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from mplog.geometry import FloatArray
from mplog.planning.astar import MotionPlanner, PlannerSettings
from mplog.planning.costmap import Costmap
from mplog.planning.grid_search import grid_astar
from mplog.primitives.kinematic import control_sampled_primitives
from mplog.primitives.primitive import MotionPrimitive
from mplog.robot import Robot
from mplog.world import World

LAB_TARGET_MS = 100.0
"""Issue 5: under 100 ms median for the lab goals with 40 exemplars."""


def kinematic_library(size: int) -> list[tuple[int, MotionPrimitive]]:
    """A designed library of 10, 40 or 160 primitives: forward arcs, and for 40 and 160 in-place turns and
    (160) a reverse speed, on ever finer grids of v and w."""
    grids: dict[int, tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]] = {
        10: ((0.5, 1.0), (-1.0, -0.5, 0.0, 0.5, 1.0), ()),
        40: ((0.25, 0.5, 0.75, 1.0), tuple(np.linspace(-1.5, 1.5, 9)), (-1.5, -1.0, 1.0, 1.5)),
        160: ((-0.3, 0.2, 0.4, 0.6, 0.8, 1.0), tuple(np.linspace(-1.5, 1.5, 25)), (-1.5, -1.2, -0.9, -0.6, -0.3,
              0.3, 0.6, 0.9, 1.2, 1.5)),
    }  # fmt: skip
    if size not in grids:
        raise ValueError(f"kinematic benchmark libraries have 10, 40 or 160 primitives, not {size}")
    speeds, rates, spins = grids[size]
    prims = control_sampled_primitives(speeds, rates)
    if spins:
        prims += control_sampled_primitives((0.0,), spins)
    return list(enumerate(prims))


def strewn_world(side: float, seed: int = 0) -> World:
    """A square room of ``side`` metres with boxes and cylinders as dense as the lab's (one per 10 m2), none
    within 1.5 m of the corners (-0.4, -0.4) and (0.4, 0.4) x side where the benchmark starts and ends."""
    rng = np.random.default_rng(seed)
    keep_clear = np.array([[-0.4, -0.4], [0.4, 0.4]]) * side
    boxes, cylinders = [], []
    while len(boxes) + len(cylinders) < round(side * side / 10.0):
        xy = rng.uniform(-0.5 * side + 0.8, 0.5 * side - 0.8, 2)
        if np.min(np.hypot(*(keep_clear - xy).T)) < 1.5:
            continue
        if rng.random() < 0.5:
            size = [*rng.uniform(0.4, 1.6, 2), 1.0]
            boxes.append({"center": xy.tolist(), "size": size, "yaw": float(rng.uniform(-np.pi, np.pi))})
        else:
            cylinders.append({"center": xy.tolist(), "radius": float(rng.uniform(0.2, 0.5)), "height": 1.0})
    doc = {"name": f"strewn{side:g}", "room": {"size": [side, side]}, "box": boxes, "cylinder": cylinders}
    return World.from_dict(doc)


@dataclass(frozen=True)
class Timing:
    wall_ms: float
    """Median wall time, milliseconds."""
    cpu_ms: float
    """Median CPU time of this process, milliseconds."""


@dataclass(frozen=True)
class CaseResult:
    name: str
    primitives: int
    map_side: float
    mp: Timing
    mp_expansions: int
    mp_length: float
    grid: Timing | None = None
    grid_expansions: int = 0
    grid_length: float = float("nan")

    @property
    def ratio(self) -> float:
        """MP A* time over grid A* time (CPU)."""
        return self.mp.cpu_ms / self.grid.cpu_ms if self.grid is not None and self.grid.cpu_ms > 0 else float("nan")


@dataclass(frozen=True)
class PlanBenchmark:
    library: str
    repeats: int
    settings: dict
    goals: list[CaseResult]
    library_sizes: list[CaseResult]
    map_sizes: list[CaseResult]
    replan: Timing
    replan_max_ms: float
    replans: int
    primitive_duration: float
    discretisation: list[dict] = field(default_factory=list)


def _timed(fn: Callable[[], object], repeats: int) -> tuple[object, Timing]:
    walls, cpus, out = [], [], None
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return out, Timing(1e3 * float(np.median(walls)), 1e3 * float(np.median(cpus)))


def _case(
    name: str,
    pairs: Sequence[tuple[int, MotionPrimitive]],
    costmap: Costmap,
    start: tuple[float, float, float],
    goal: tuple[float, float],
    settings: PlannerSettings,
    repeats: int,
    with_grid: bool = True,
) -> CaseResult:
    planner = MotionPlanner(pairs, costmap, settings)
    plan, mp_time = _timed(lambda: planner.plan(start, goal), repeats)
    side = costmap.grid.extent[1] - costmap.grid.extent[0]
    result = CaseResult(name, len(pairs), side, mp_time, plan.expansions, plan.length)  # type: ignore[attr-defined]
    if not with_grid:
        return result
    path, grid_time = _timed(lambda: grid_astar(costmap, start[:2], goal), repeats)
    return CaseResult(
        name, len(pairs), side, mp_time, result.mp_expansions, result.mp_length,
        grid_time, path.expansions, path.length,  # type: ignore[attr-defined]
    )  # fmt: skip


def sweep_pairs(seed: int = 0) -> list[tuple[World, tuple[float, float, float], tuple[float, float]]]:
    """Seeded start/goal pairs 0.6 m clear of obstacles: in the lab at least 3 m apart, in open at least 8 m."""
    rng = np.random.default_rng(seed)
    pairs = []
    for name, half, apart, tries in (("lab", 4.5, 3.0, 8), ("open", 9.0, 8.0, 5)):
        world = World.load(name)
        cm = Costmap.from_world(world, 0.3)
        for _ in range(tries):
            s, g = _clear_point(cm, half, rng), _clear_point(cm, half, rng)
            if np.hypot(*(s - g)) > apart:
                pairs.append((world, (float(s[0]), float(s[1]), float(rng.uniform(-3, 3))), (float(g[0]), float(g[1]))))
    return pairs


def _clear_point(costmap: Costmap, half: float, rng: np.random.Generator) -> FloatArray:
    while True:
        p = rng.uniform(-half, half, 2)
        if costmap.clearance_at(p) > 0.6:
            return p


def sweep_settings(
    pairs: Sequence[tuple[int, MotionPrimitive]],
    settings: PlannerSettings,
    advance: Callable[[float], None],
    robot: Robot | None = None,
) -> list[dict]:
    """CPU time, expansions and cost over ``sweep_pairs`` for heuristic weights x cell sizes x heading bins.

    Costs are compared with the cheapest plan any setting found for the same pair; this is how the
    defaults were chosen.
    """
    radius = (robot or Robot.load("jackal")).footprint_radius
    cases = sweep_pairs()
    costmaps = {w.name: Costmap.from_world(w, radius) for w, _, _ in cases}
    rows, costs = [], []
    for weight in (1.0, 1.05):
        for cell in (0.1, 0.15, 0.2):
            for bins in (36, 72):
                s = PlannerSettings(
                    **{**settings.to_dict(), "heuristic_weight": weight, "xy_cell": cell, "yaw_bins": bins}
                )
                planners = {name: MotionPlanner(pairs, cm, s) for name, cm in costmaps.items()}
                cpu, exp, cost = [], [], []
                for world, start, goal in cases:
                    c0 = time.process_time()
                    plan = planners[world.name].plan(start, goal)
                    cpu.append(1e3 * (time.process_time() - c0))
                    exp.append(plan.expansions)
                    cost.append(plan.cost)
                rows.append({"heuristic_weight": weight, "xy_cell": cell, "yaw_bins": bins, "pairs": len(cases),
                             "median_cpu_ms": float(np.median(cpu)), "max_cpu_ms": float(np.max(cpu)),
                             "median_expansions": float(np.median(exp))})  # fmt: skip
                costs.append(cost)
                advance(1)
    best = np.min(np.array(costs), axis=0)
    for row, cost in zip(rows, costs, strict=True):
        excess = np.array(cost) / best - 1.0
        row["mean_cost_excess"], row["max_cost_excess"] = float(excess.mean()), float(excess.max())
    return rows


def benchmark_plan(
    robot: Robot,
    repeats: int = 5,
    settings: PlannerSettings | None = None,
    sweep: bool = False,
    advance: Callable[[float], None] = lambda amount=1: None,
    library: Sequence[tuple[int, MotionPrimitive]] | None = None,
    library_name: str = "",
) -> PlanBenchmark:
    """Run every workload of the module docstring; ``sweep`` adds ``sweep_settings``' table (a few minutes).

    ``library`` (called ``library_name`` in the report) replaces the 40-primitive designed library in the
    goal, map size, replanning and sweep workloads; the library size workload stays designed.
    """
    settings = settings or PlannerSettings()
    radius = robot.footprint_radius
    lab = Costmap.from_world(World.load("lab"), radius)
    open_map = Costmap.from_world(World.load("open"), radius)
    lib40 = list(library) if library is not None else kinematic_library(40)
    goals = [
        _case("lab (0,0) -> (3,2)", lib40, lab, (0.0, 0.0, 0.0), (3.0, 2.0), settings, repeats),
        _case("lab (0,0) -> (3,-2)", lib40, lab, (0.0, 0.0, 0.0), (3.0, -2.0), settings, repeats),
        _case("open (-8,-8) -> (8,8)", lib40, open_map, (-8.0, -8.0, 0.0), (8.0, 8.0), settings, repeats),
    ]
    advance(3)
    sizes = []
    for n in (10, 40, 160):
        pairs = kinematic_library(n)
        sizes.append(_case("lab (0,0) -> (3,2)", pairs, lab, (0.0, 0.0, 0.0), (3.0, 2.0), settings, repeats))
        advance(1)
    maps = []
    for side in (10.0, 20.0, 50.0):
        cm = Costmap.from_world(strewn_world(side), radius)
        a, b = 0.4 * side, -0.4 * side
        maps.append(_case(f"strewn {side:g} m ({b:g},{b:g}) -> ({a:g},{a:g})", lib40, cm, (b, b, 0.0), (a, a),
                          settings, max(1, repeats // 2)))  # fmt: skip
        advance(1)
    # Replanning from where each step of the lab plan is expected to end, as a robot would between primitives.
    planner = MotionPlanner(lib40, lab, settings)
    plan = planner.plan((0.0, 0.0, 0.0), (3.0, 2.0))
    replan_times = [
        _timed(lambda pose=step.start_pose: planner.plan(pose, (3.0, 2.0)), repeats)[1] for step in plan.steps
    ]
    advance(1)
    table = sweep_settings(lib40, settings, advance) if sweep else []
    return PlanBenchmark(
        library=library_name if library is not None else "designed (forward kinematics of the unicycle), 40 primitives",
        repeats=repeats,
        settings=settings.to_dict(),
        goals=goals,
        library_sizes=sizes,
        map_sizes=maps,
        replan=Timing(
            float(np.median([t.wall_ms for t in replan_times])), float(np.median([t.cpu_ms for t in replan_times]))
        ),
        replan_max_ms=float(max(t.wall_ms for t in replan_times)),
        replans=len(replan_times),
        primitive_duration=float(np.median([p.duration for _, p in lib40])),
        discretisation=table,
    )
