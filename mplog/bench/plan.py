"""``mplog bench plan``: how fast the motion-primitive A* plans, over seeded random start/goal pairs per map.

Maps: the lab and open worlds (short queries, 2.5 to 4.5 m apart), open cross-map (at least 12 m apart), a
50 m room strewn with obstacles as densely as the lab, and a generated 100 m x 60 m warehouse (racks and
aisles) at 5 cm. Libraries: a designed one (forward kinematics of the unicycle, 40 primitives) and learned
ones: the exemplars mplog's clustering learns from the windows of generated teleoperation
(``learned_library``; they drift in heading as extracted primitives do), about 10, 40 and 200 of them, or a
library file. Per query: CPU time of this process (the machine may be shared), expansions, cost; then
replanning to the same goal from where the plan's first step ends (as the navigator does, reusing the
heuristic), and, on a subset, the cost of plain A* (weight 1) to check the weighted plan. Per workload also
the median CPU time per expansion of the plans found (derived from the stored results).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import pickle
import resource
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from mplog.bench.record import Measured
from mplog.errors import PlanningError
from mplog.geometry import FloatArray
from mplog.planning.astar import MotionPlanner, PlannerSettings
from mplog.planning.costmap import Costmap
from mplog.primitives.kinematic import control_sampled_primitives
from mplog.primitives.primitive import MotionPrimitive
from mplog.robot import Robot
from mplog.sim.teleop_primitives import synthetic_teleop_primitives
from mplog.world import World

TARGETS_MS = {"short": 10.0, "cross": 50.0, "large": 200.0}
"""Median CPU time each kind of query should take; large maps also 1 s at the 95th percentile."""
LARGE_P95_MS = 1000.0
REPLAN_TARGET_MS = 5.0
COST_EXCESS_TARGET = 0.05
"""The weighted plan's cost at most 5% over plain A*'s (weight 1), where checked."""
DOCUMENT_VERSION = 2
"""Of ``mplog.bench_plan`` (the time per expansion is derived from the stored results: no new version)."""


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
    boxes: list[dict[str, Any]] = []
    cylinders: list[dict[str, Any]] = []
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


def warehouse_world(seed: int = 0) -> World:
    """A generated 100 m x 60 m warehouse: three blocks of racks (1.2 m deep, 2.8 m aisles), 4 m cross aisles
    and 6 m lanes along the walls, pillars in the lanes and a few pallets left in aisles."""
    rng = np.random.default_rng(seed)
    boxes, cylinders = [], []
    for x0 in (-40.0, -12.0, 16.0):  # blocks 24 m long
        y = -24.0
        while y <= 24.0:
            boxes.append({"center": [x0 + 12.0, y], "size": [24.0, 1.2, 2.0], "yaw": 0.0})
            y += 4.0
    for x in np.arange(-44.0, 45.0, 8.0):
        for y in (-27.5, 27.5):
            cylinders.append({"center": [float(x), y], "radius": 0.3, "height": 3.0})
    for _ in range(12):
        x, row = float(rng.uniform(-38.0, 38.0)), int(rng.integers(0, 12))
        boxes.append({"center": [x, -22.0 + 4.0 * row], "size": [1.2, 0.8, 1.0], "yaw": 0.0})
    return World.from_dict({"name": "warehouse-generated", "room": {"size": [100.0, 60.0]}, "box": boxes,
                            "cylinder": cylinders})  # fmt: skip


LEARNED_LOG_SECONDS = 2600.0
"""Seconds of generated teleoperation the learned libraries are clustered from (at least: ``learned_library`` takes
13 s of log per primitive above 200)."""


def learned_library(size: int, seed: int = 0) -> list[tuple[int, MotionPrimitive]]:
    """What mplog learns from a log for ``--clusters size``: the enabled exemplars (cluster id, primitive) of
    ``build_library`` with ``ClusterSettings(clusters=size, method="two-stage")``, the product's defaults
    otherwise, over the moving windows of ``LEARNED_LOG_SECONDS`` of generated teleoperation of ``seed``
    (``mplog.sim.teleop_primitives``; they drift in heading as extracted primitives do).

    One log for 10, 40 and 200: about 2,400 windows (the few that barely move, under 5 cm and 0.2 rad, are
    left out: a planner gains nothing from them), so 12 or more per cluster at 200. Affinity propagation
    searches its preference for about ``size`` clusters and may end a few off (it gives 10, 40 and 200 for
    seed 0); the library has as many primitives as it found, and the bench reports that count. Two-stage,
    because exact affinity propagation over this many windows is the slow case ``mplog bench cluster`` times;
    ``method="auto"`` would choose two-stage too above 2,000 windows. Learning the libraries is part of the
    bench's own run, never of a query's time. Deterministic for a given seed (the clustering's own seed is the
    default, 0).
    """
    from mplog.primitives.cluster import ClusterSettings, build_library  # scikit-learn: not in planning_peak_mb's

    prims = synthetic_teleop_primitives(duration=max(LEARNED_LOG_SECONDS, 13.0 * size), seed=seed)
    moving = [p for p in prims if np.hypot(*p.end_pose[:2]) > 0.05 or abs(p.end_pose[2]) > 0.2]
    library = build_library(moving, ClusterSettings(clusters=size, method="two-stage"))
    return library.enabled_exemplars()


@dataclass(frozen=True)
class Query:
    start: tuple[float, float, float]
    goal: tuple[float, float]


def random_queries(
    costmap: Costmap, count: int, apart: tuple[float, float], seed: int = 0, clear: float = 0.6
) -> list[Query]:
    """``count`` seeded start poses and goals, ``clear`` metres from obstacles, ``apart`` (min, max) metres apart
    and in one traversable region (so a plan exists for a robot that can turn)."""
    rng = np.random.default_rng(seed)
    xmin, xmax, ymin, ymax = costmap.grid.extent
    queries: list[Query] = []
    for _ in range(200 * count):
        if len(queries) == count:
            break
        s, g = rng.uniform((xmin, ymin), (xmax, ymax), (2, 2))
        if not (apart[0] <= np.hypot(*(s - g)) <= apart[1]):
            continue
        if min(costmap.clearance_at(s), costmap.clearance_at(g)) < costmap.robot_radius + clear:
            continue
        if costmap.region_at(s) != costmap.region_at(g):
            continue
        queries.append(Query((float(s[0]), float(s[1]), float(rng.uniform(-np.pi, np.pi))), (float(g[0]), float(g[1]))))
    return queries


@dataclass(frozen=True)
class QueryResult:
    cpu_ms: float
    """CPU time of the first plan (heuristic included), milliseconds; the time limit's if it failed."""
    expansions: int
    cost: float
    """nan where no plan was found."""
    length: float
    replan_cpu_ms: float = float("nan")
    """Replanning to the same goal from where the first step ends."""
    optimum_cost: float = float("nan")
    """The cost of plain A* (weight 1), on the checked subset."""


@dataclass(frozen=True)
class Workload:
    map_name: str
    kind: str
    """``short``, ``cross`` or ``large``: which target applies."""
    library: str
    primitives: int
    results: list[QueryResult]

    def _ok(self) -> list[QueryResult]:
        return [r for r in self.results if np.isfinite(r.cost)]

    @property
    def failures(self) -> int:
        return len(self.results) - len(self._ok())

    @property
    def median_ms(self) -> float:
        return float(np.median([r.cpu_ms for r in self.results]))

    @property
    def p95_ms(self) -> float:
        return float(np.percentile([r.cpu_ms for r in self.results], 95))

    @property
    def median_expansions(self) -> float:
        """Over the plans found (nan if none)."""
        ok = self._ok()
        return float(np.median([r.expansions for r in ok])) if ok else float("nan")

    @property
    def us_per_expansion(self) -> float:
        """Median over the plans found of CPU time per expansion, microseconds (heuristic included; nan if none)."""
        per = [1e3 * r.cpu_ms / r.expansions for r in self._ok() if r.expansions > 0]
        return float(np.median(per)) if per else float("nan")

    @property
    def replan_median_ms(self) -> float:
        times = [r.replan_cpu_ms for r in self.results if np.isfinite(r.replan_cpu_ms)]
        return float(np.median(times)) if times else float("nan")

    @property
    def cost_excess(self) -> tuple[float, float, int]:
        """Median and largest cost over the weight-1 optimum (fractions), and how many pairs were checked."""
        excess = [r.cost / r.optimum_cost - 1.0 for r in self.results if np.isfinite(r.optimum_cost)]
        if not excess:
            return float("nan"), float("nan"), 0
        return float(np.median(excess)), float(np.max(excess)), len(excess)


@dataclass(frozen=True)
class PlanBenchmark:
    pairs: int
    large_pairs: int
    settings: dict
    workloads: list[Workload]
    peak_rss_mb: float
    """Largest resident memory of the bench process, MB (after the largest map; the libraries' clustering and
    OMPL included)."""
    load: str
    """``uptime``'s load averages when the bench ended."""
    peers: list[dict] = field(default_factory=list)
    discretisation: list[dict] = field(default_factory=list)
    planning_peak_mb: dict[str, float] = field(default_factory=dict)
    """Per large map: the peak resident memory of a fresh process planning on it (``planning_peak_mb``)."""


def run_queries(
    planner: MotionPlanner, queries: Sequence[Query], optimum: MotionPlanner | None, checked: int
) -> list[QueryResult]:
    """Plan every query (CPU time), replan from the end of each plan's first step, and on the first ``checked``
    queries plan again with ``optimum`` (weight 1) for the cost check."""
    out = []
    for i, q in enumerate(queries):
        c0 = time.process_time()
        try:
            plan = planner.plan(q.start, q.goal)
        except PlanningError:
            out.append(QueryResult(1e3 * (time.process_time() - c0), 0, float("nan"), float("nan")))
            continue
        cpu = 1e3 * (time.process_time() - c0)
        replan = float("nan")
        if plan.steps:
            c0 = time.process_time()
            with contextlib.suppress(PlanningError):
                planner.plan(plan.steps[0].end_pose, q.goal)
                replan = 1e3 * (time.process_time() - c0)
        best = float("nan")
        if optimum is not None and i < checked:
            with contextlib.suppress(PlanningError):
                best = optimum.plan(q.start, q.goal).cost
        out.append(QueryResult(cpu, plan.expansions, plan.cost, plan.length, replan, best))
    return out


LARGE_MAPS: dict[str, Callable[[], World]] = {
    "strewn 50 m": lambda: strewn_world(50.0),
    "warehouse 100 x 60 m": warehouse_world,
}


def planning_peak_mb(
    map_name: str,
    radius: float,
    libraries: Sequence[Sequence[tuple[int, MotionPrimitive]]],
    queries: Sequence[Query],
    settings: PlannerSettings,
) -> float:
    """The peak resident memory (MB) of a fresh Python process that builds the costmap of the large map
    ``map_name`` and plans ``queries`` on it with each library in turn, one planner at a time: what planning
    there costs a process (imports, costmap, planner, search), without the bench's own baggage (the libraries'
    clustering, OMPL, the CLI, the other maps). A new interpreter rather than a forked or spawned child, which
    would carry or re-import the bench's modules."""
    work = pickle.dumps((map_name, radius, libraries, queries, settings))
    code = "import sys; from mplog.bench.plan import plan_and_report_peak; plan_and_report_peak(sys.stdin.buffer)"
    done = subprocess.run([sys.executable, "-c", code], input=work, capture_output=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"the memory probe on {map_name} failed: {done.stderr.decode(errors='replace')[-300:]}")
    return float(done.stdout.decode().split()[-1])


def plan_and_report_peak(source: BinaryIO) -> None:
    """``planning_peak_mb``'s process: read its pickled arguments from ``source``, plan, print the peak (MB)."""
    map_name, radius, libraries, queries, settings = pickle.load(source)
    costmap = Costmap.from_world(LARGE_MAPS[map_name](), radius)
    for lib in libraries:
        planner = MotionPlanner(lib, costmap, settings)
        for q in queries:
            with contextlib.suppress(PlanningError):
                planner.plan(q.start, q.goal)
        del planner
    # VmHWM, the peak of this process's own memory: getrusage's ru_maxrss keeps the forking parent's across exec.
    status = Path("/proc/self/status").read_text().split("VmHWM:")[1]
    print(float(status.split()[0]) / 1024.0)


LARGE_OPTIMUM_EXPANSIONS = 5_000_000
"""Expansions plain A* may take on a large map before it gives up: the bound of ``large_optimum_costs``, far above a
weighted plan's ``max_expansions`` (plain A* on the large maps takes many times the weighted search's expansions)."""


def large_optimum_costs(
    pairs: Sequence[tuple[int, MotionPrimitive]], costmap: Costmap, settings: PlannerSettings, queries: Sequence[Query]
) -> list[float]:
    """The cost of plain A* (``settings``, weight 1) for each query (nan where it finds none), planned in a forked
    process: its search trees take a gigabyte or more, which the bench's peak memory (the planner's own, at the
    settings under test) must not count. Obstacle-bound cells of 0.1 m: a tighter bound, still admissible, so the
    same optimum in fewer expansions."""
    exact = replace(settings, heuristic_cell=0.1, max_expansions=LARGE_OPTIMUM_EXPANSIONS, time_limit=3600.0)

    def work() -> list[float]:
        planner = MotionPlanner(pairs, costmap, exact)
        costs = []
        for q in queries:
            try:
                costs.append(planner.plan(q.start, q.goal).cost)
            except PlanningError:
                costs.append(float("nan"))
        return costs

    context = multiprocessing.get_context("fork")
    answer = context.SimpleQueue()
    child = context.Process(target=lambda: answer.put(work()))
    child.start()
    child.join()
    if child.exitcode != 0:
        raise RuntimeError(f"the plain A* check stopped with exit code {child.exitcode}")
    costs: list[float] = answer.get()
    return costs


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
    pairs: int = 50,
    large_pairs: int = 50,
    settings: PlannerSettings | None = None,
    sweep: bool = False,
    advance: Callable[[float], None] = lambda amount: None,
    library: Sequence[tuple[int, MotionPrimitive]] | None = None,
    library_name: str = "",
    checked: int = 10,
    peers: bool = False,
    peer_pairs: int = 10,
    checked_large: int = 3,
    memory_pairs: int = 10,
) -> PlanBenchmark:
    """Every map x library of the module docstring over ``pairs`` queries each (``large_pairs`` on the large
    maps); ``checked`` of them also with weight 1 (``checked_large`` on the large maps, in a child process:
    ``large_optimum_costs``); ``memory_pairs`` of each large map are planned again in a fresh process to measure
    the planner's memory there (``planning_peak_mb``); ``peers`` runs the first ``peer_pairs`` queries of each
    map through OMPL as well (``mplog.bench.peers``); ``sweep`` adds ``sweep_settings``' table (a few
    minutes)."""
    from mplog.bench.peers import compare_with_ompl

    settings = settings or PlannerSettings()
    optimum_settings = PlannerSettings(**{**settings.to_dict(), "heuristic_weight": 1.0, "escalate_after": 0})
    radius = robot.footprint_radius
    designed = ("designed", kinematic_library(40))
    learned = (library_name, list(library)) if library is not None else ("learned", learned_library(40))
    # The learned 10 and 200 on the large maps, clustered once for both (seconds each: ``learned_library``).
    other_sizes = [] if library is not None else [("learned", learned_library(n)) for n in (10, 200)]
    maps = [
        ("lab", "short", lambda: Costmap.from_world(World.load("lab"), radius), (2.5, 4.5), [designed, learned]),
        ("open", "short", lambda: Costmap.from_world(World.load("open"), radius), (2.5, 4.5), [designed, learned]),
        ("open", "cross", lambda: Costmap.from_world(World.load("open"), radius), (12.0, 30.0), [designed, learned]),
        ("strewn 50 m", "large", lambda: Costmap.from_world(LARGE_MAPS["strewn 50 m"](), radius), (25.0, 80.0),
         [designed, learned, *other_sizes]),
        ("warehouse 100 x 60 m", "large", lambda: Costmap.from_world(LARGE_MAPS["warehouse 100 x 60 m"](), radius),
         (30.0, 120.0),
         [designed, learned, *other_sizes]),
    ]  # fmt: skip
    workloads, peer_rows = [], []
    planning_peak: dict[str, float] = {}
    for seed, (map_name, kind, build, apart, libraries) in enumerate(maps):
        costmap = build()
        queries = random_queries(costmap, large_pairs if kind == "large" else pairs, apart, seed=seed)
        for name, lib in libraries:
            planner = MotionPlanner(lib, costmap, settings)
            optimum = MotionPlanner(lib, costmap, optimum_settings) if kind != "large" else None
            results = run_queries(planner, queries, optimum, checked)
            if kind == "large" and checked_large > 0:
                best = large_optimum_costs(lib, costmap, optimum_settings, queries[:checked_large])
                results[: len(best)] = [replace(r, optimum_cost=c) for r, c in zip(results, best, strict=False)]
            workloads.append(Workload(map_name, kind, name, len(lib), results))
            advance(1)
        if kind == "large" and memory_pairs > 0:
            planning_peak[map_name] = planning_peak_mb(map_name, radius, [lib for _, lib in libraries],
                                                       queries[:memory_pairs], settings)  # fmt: skip
        if peers:
            mine = [r for w in workloads[-len(libraries) :] if w.library == "designed" for r in w.results]
            label = f"{map_name} ({kind})"
            peer_rows.append(compare_with_ompl(label, costmap, queries[:peer_pairs], mine[:peer_pairs]))
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    table = sweep_settings(designed[1], settings, advance) if sweep else []
    load = " ".join(f"{v:.1f}" for v in os.getloadavg())
    return PlanBenchmark(pairs, large_pairs, settings.to_dict(), workloads, peak, load, peer_rows, table, planning_peak)


def _planning_memory(peaks: dict[str, float]) -> str:
    """The fresh-process peaks per large map, as the table's first line gives them."""
    if not peaks:
        return ""
    return "; of a fresh process planning there: " + ", ".join(f"{name} {mb:.0f} MB" for name, mb in peaks.items())


def report_lines(result: PlanBenchmark) -> list[str]:
    """The benchmark as Markdown tables: mplog per workload against its target, then OMPL beside mplog."""
    s = result.settings
    lines = [
        f"{result.pairs} seeded start/goal pairs per map ({result.large_pairs} on the large ones); CPU time of the "
        f"bench process; heuristic {s['heuristic']}, weight {s['heuristic_weight']:g} "
        f"({s['escalated_weight']:g} after {s['escalate_after']:,} expansions), closed set {s['xy_cell']:g} m x "
        f"{s['yaw_bins']} headings; a plan that stops at {s['max_expansions']:,} expansions counts as failed, with its "
        f"time; load average at the end {result.load}; peak resident memory of the bench process "
        f"{result.peak_rss_mb:.0f} MB{_planning_memory(result.planning_peak_mb)}.",
        "",
        "| map | library | MPs | median ms | p95 ms | target ms | failed | expansions (found) | us / expansion (found) "
        "| replan ms | cost over weight 1 (median / max, pairs) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for w in result.workloads:
        target = f"{TARGETS_MS[w.kind]:g}" + (f" / p95 {LARGE_P95_MS:g}" if w.kind == "large" else "")
        med, top, n = w.cost_excess
        excess = f"{100 * med:+.2f}% / {100 * top:+.2f}% ({n})" if n else "not checked"
        lines.append(
            f"| {w.map_name} ({w.kind}) | {w.library} | {w.primitives} | {w.median_ms:.1f} | {w.p95_ms:.1f} | {target} "
            f"| {w.failures} | {w.median_expansions:.0f} | {w.us_per_expansion:.1f} | {w.replan_median_ms:.1f} "
            f"| {excess} |"
        )
    if result.peers:
        lines += [
            "",
            "| map | pairs | mplog ms | mplog m | OMPL | RRTConnect ms (m) | BIT* first ms (m) | BIT* 1 s m "
            "| mplog / RRTConnect time | OMPL paths off mplog's check / touching |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for p in result.peers:
            if "rrtconnect_ms" not in p:
                lines.append(f"| {p['map']} | {p['pairs']} | {p['mplog_ms']:.1f} | {p['mplog_length']:.2f} "
                             f"| {p['ompl']} | - | - | - | - | - |")  # fmt: skip
                continue
            off = sum(p[f"{k}_off_margin"] for k in ("rrtconnect", "bitstar_first", "bitstar_1s"))
            touch = sum(p[f"{k}_touching"] for k in ("rrtconnect", "bitstar_first", "bitstar_1s"))
            solved = sum(p[f"{k}_solved"] for k in ("rrtconnect", "bitstar_first", "bitstar_1s"))
            lines.append(
                f"| {p['map']} | {p['pairs']} | {p['mplog_ms']:.1f} | {p['mplog_length']:.2f} | {p['ompl']} "
                f"| {p['rrtconnect_ms']:.1f} ({p['rrtconnect_length']:.2f}) "
                f"| {p['bitstar_first_ms']:.1f} ({p['bitstar_first_length']:.2f}) | {p['bitstar_1s_length']:.2f} "
                f"| {p['mplog_ms'] / p['rrtconnect_ms']:.1f} | {off} / {touch} of {solved} |"
            )
    return lines


def plan_bench(
    robot: Robot,
    library: Path | None,
    *,
    pairs: int,
    large_pairs: int,
    checked: int,
    checked_large: int,
    memory_pairs: int,
    peers: bool,
    peer_pairs: int,
    max_expansions: int,
    sweep: bool,
    markdown: Path | None = None,
) -> Measured:
    """``mplog bench plan``: ``benchmark_plan`` with a learned ``library`` file or the generated ones; its tables
    (also written to ``markdown``), then the settings sweep's lines where it ran."""
    from mplog.io.atomic import write_text
    from mplog.planning.pipeline import load_motions
    from mplog.progress import task

    loaded = load_motions(library)[0] if library is not None else None
    name = f"{library.name} ({len(loaded)} enabled primitives)" if library is not None and loaded is not None else ""
    settings = PlannerSettings(max_expansions=max_expansions, time_limit=3600.0)
    with task("bench plan", total=14 + (12 if sweep else 0)) as advance:
        result = benchmark_plan(
            robot, pairs, large_pairs, settings, sweep=sweep, advance=advance, library=loaded, library_name=name,
            checked=checked, checked_large=checked_large, memory_pairs=memory_pairs, peers=peers, peer_pairs=peer_pairs,
        )  # fmt: skip
    lines = report_lines(result)
    if markdown is not None:
        write_text(markdown, "\n".join(lines) + "\n")
    return Measured("plan", DOCUMENT_VERSION, [*lines, *_sweep_lines(result.discretisation)], asdict(result))


def _sweep_lines(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The settings sweep (``--sweep``), a line per setting."""
    if not rows:
        return []
    lines = [f"settings sweep over {rows[0]['pairs']} start/goal pairs in lab and open"]
    lines += [
        f"weight {row['heuristic_weight']:.2f}, cell {row['xy_cell']:.2f} m, {row['yaw_bins']:>2} bins: "
        f"median {row['median_cpu_ms']:6.1f} ms (max {row['max_cpu_ms']:6.1f}), "
        f"{row['median_expansions']:6.0f} expansions, cost +{100 * row['mean_cost_excess']:.2f}% on average "
        f"(+{100 * row['max_cost_excess']:.2f}% at most) over the best"
        for row in rows
    ]
    return lines


def _workload(doc: dict[str, Any]) -> Workload:
    """A workload read back from its JSON (where nan was written as null)."""
    nan = float("nan")
    results = [QueryResult(**{k: nan if v is None else v for k, v in r.items()}) for r in doc["results"]]  # type: ignore[arg-type]
    return Workload(**{**doc, "results": results})


def from_document(doc: dict[str, Any]) -> PlanBenchmark:
    """The benchmark read back from its ``mplog.bench_plan`` document (for ``report_lines``)."""
    fields = {f: doc[f] for f in PlanBenchmark.__dataclass_fields__ if f in doc}
    return PlanBenchmark(**{**fields, "workloads": [_workload(w) for w in doc["workloads"]]})


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench plan``: median CPU time per kind of query (range over maps and
    libraries), replanning, failures, cost over weight 1, and OMPL beside it where it ran.

    Not the time per expansion (``Workload.us_per_expansion``, in the tables): it would change the committed
    benchmarks page until ``mplog bench page`` is run again."""
    workloads = [_workload(w) for w in doc["workloads"]]
    parts = []
    for kind in TARGETS_MS:
        chosen = [w for w in workloads if w.kind == kind]
        if chosen:
            medians = [w.median_ms for w in chosen]
            failed = f"{sum(w.failures for w in chosen)}/{sum(len(w.results) for w in chosen)}"
            parts.append(f"{kind} {min(medians):.1f}-{max(medians):.1f} ms ({failed} failed)")
    text = f"median CPU {', '.join(parts)}; failed = stopped at {doc['settings']['max_expansions']:,} expansions"
    peaks = doc.get("planning_peak_mb", {})
    if peaks:
        text += f"; memory planning on the large maps {max(peaks.values()):.0f} MB at most"
    replan = [w.replan_median_ms for w in workloads if np.isfinite(w.replan_median_ms)]
    if replan:
        text += f"; replanning {min(replan):.1f}-{max(replan):.1f} ms"
    excess = [w.cost_excess[1] for w in workloads if w.cost_excess[2]]
    if excess:
        text += f"; cost at most {100 * max(excess):+.1f}% over weight 1"
    if not doc["peers"]:
        return text + "; OMPL not run (no --peers)"
    absent = [p["ompl"] for p in doc["peers"] if "rrtconnect_ms" not in p]
    if absent:
        return text + f"; OMPL {absent[0]}"
    ratios = [p["mplog_ms"] / p["rrtconnect_ms"] for p in doc["peers"]]
    return text + f"; mplog / OMPL RRTConnect time {min(ratios):.2f}-{max(ratios):.2f}"
