"""A* over the motion-primitive search space (the paper's Algorithm 2).

A state is a continuous pose (x, y, yaw). Its successors are every enabled primitive of the library,
transformed to the pose, whose whole path passes the costmap's collision check. Edges cost the
primitive's path length (the paper), or its duration, plus a penalty per radian turned. The closed set
is kept on cells (x, y cell of ``xy_cell`` metres, ``yaw_bins`` heading bins), as in LaValle's *Planning
Algorithms*: the first state expanded in a cell stands for the whole cell, which keeps the search finite
where primitives reach nearly the same pose along many routes.

Heuristic: the straight-line distance to the goal region, ``max(0, distance - xy_tolerance)``, times the
least cost any primitive pays per metre of displacement (``PrimitiveSet.cost_per_metre``). It never
exceeds the true cost and is consistent, so with ``heuristic_weight = 1`` and on a lattice (primitives
whose ends land on cell representatives) A* returns exactly the cost Dijkstra (``heuristic="none"``)
returns; with continuous states the answer is optimal up to the cell discretisation. The default weight
of 1.05 makes it weighted A*: with a consistent heuristic and no re-expansion the plan costs at most
1.05 times that optimum; a search still going after ``escalate_after`` expansions (5,000) raises the weight
to ``escalated_weight`` (1.15), and its plan's bound with it. ``heuristic="grid"`` (the default) takes the
larger of the straight line and an obstacle-aware lower bound on a coarse grid (``mplog.planning.heuristic``,
admissible by construction, kept per goal so replanning to one goal reuses it): far fewer expansions around
obstacles. The beta penalty grid (``penalty.py``) is added to either, as the paper does, to steer the search
away from places where executions failed (see there for what that costs).

The goal is reached when an expanded state lies within ``xy_tolerance`` of the goal and, if the goal has
a heading, within ``yaw_tolerance`` of it. Successor generation and collision checks run on arrays: one
expansion transforms every primitive's end pose and collision samples at once.

Starting near an obstacle (a robot that drifted near a box): a start inside the costmap's margin but clear of
every obstacle by ``Costmap.start_clearance`` is planned from, and from the start, and from the states outside
traversable space that its primitives reach, a primitive may pass through cells inside the margin as long as
no sample there is nearer to an obstacle than the state it leaves (the costmap's escape rule, exact like the
rest). Every other state keeps the plain rule: all samples in traversable cells. So a robot on the edge of
traversable space, whose every primitive would graze the margin, can still move along or away from the
obstacle. Goals still need a traversable cell.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from functools import cached_property
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mplog.errors import ConfigError, InputError, PlanningError
from mplog.geometry import FloatArray, se2_compose, wrap_angle
from mplog.grid import UNKNOWN
from mplog.planning import corner_field, expansion
from mplog.planning.costmap import Costmap
from mplog.planning.heuristic import ObstacleBound
from mplog.planning.penalty import PenaltyGrid
from mplog.planning.plan import Plan, PlanStep
from mplog.planning.primitive_set import CostMode, PrimitiveSet
from mplog.primitives.primitive import MotionPrimitive

HeuristicKind = Literal["euclidean", "grid", "none"]

KEPT_CLOSED_SET_BYTES = 32 * 2**20
"""Closed sets up to this size are kept between searches (``MotionPlanner._closed_set``): a 20 m map at the
default cells (0.15 m, 72 headings) takes 10 MB, the 100 m x 60 m warehouse 154 MB."""


@dataclass(frozen=True)
class PlannerSettings:
    xy_cell: float = 0.15
    """Side of the closed set's x, y cells, metres."""
    yaw_bins: int = 72
    """Number of heading bins of the closed set. The defaults (0.15 m, 72 bins, weight 1.05) were chosen
    with ``mplog bench plan --sweep`` (10 start/goal pairs in lab and open, 40 designed primitives; its
    table is in the planning page of the manual): larger cells and fewer bins are faster and slightly costlier."""
    xy_tolerance: float = 0.25
    """The goal is reached within this distance, metres."""
    yaw_tolerance: float = 0.35
    """...and within this heading error, radians, when the goal has a heading."""
    cost: CostMode = "length"
    """Edge cost: ``length`` (metres, the paper) or ``time`` (seconds)."""
    turn_penalty: float = 0.1
    """Added cost per radian turned (in the unit of ``cost``). With none, turning in place is free and the
    search wanders through every heading at every place: measured (0.1 m cells, weight 1) in the lab, (0, 0)
    to (3, 2) with the 41 designed primitives took 10,576 expansions at 0, 563 at 0.1 (3.40 and 3.50 m paths)."""
    heuristic: HeuristicKind = "grid"
    """``grid`` (obstacle-aware), ``euclidean`` (the straight line) or ``none`` (Dijkstra); all admissible."""
    heuristic_cell: float = 0.2
    """Side of the coarse cells of the ``grid`` heuristic, metres (rounded to whole costmap cells)."""
    heuristic_weight: float = 1.05
    """The heuristic is multiplied by this (weighted A*): the plan costs at most this many times the
    optimum on the search graph; 1 gives plain A*. In the sweep, weight 1 took 181 ms median and 2,444
    expansions, 1.05 took 14 ms and 170 expansions, for plans 0.25% costlier on average (0.85% at most)."""
    escalate_after: int = 5000
    """Expansions after which a search that has not reached the goal raises its heuristic weight to
    ``escalated_weight`` (from the first check, every 64 expansions, at or past it; 0: never). The obstacle bound
    is admissible, so it falls short of what primitives can do by their own overhead (turns, a lattice's detours:
    plans cost 2 to 5% more than the bound at their start on 7 warehouse queries), and at 1.05 a long query
    expands a wide band around its route: measured on 12 warehouse queries, 59,207 expansions median at 1.05
    against 2,058 at 1.15. Short queries finish long before, at ``heuristic_weight``."""
    escalated_weight: float = 1.15
    """The weight after ``escalate_after`` (it never lowers ``heuristic_weight``): such a plan costs at most this many
    times the optimum. Plain A* is ``heuristic_weight`` 1 with ``escalate_after`` 0."""
    max_expansions: int = 200_000
    time_limit: float = 10.0
    """Seconds of search before giving up."""

    def __post_init__(self) -> None:
        checks = [
            (self.xy_cell > 0, f"xy cell must be positive, got {self.xy_cell}"),
            (self.yaw_bins >= 1, f"yaw bins must be at least 1, got {self.yaw_bins}"),
            (self.xy_tolerance >= 0, f"xy tolerance must be zero or positive, got {self.xy_tolerance}"),
            (self.yaw_tolerance >= 0, f"yaw tolerance must be zero or positive, got {self.yaw_tolerance}"),
            (self.heuristic in ("euclidean", "grid", "none"), f"unknown heuristic '{self.heuristic}'"),
            (self.heuristic_cell > 0, f"heuristic cell must be positive, got {self.heuristic_cell}"),
            (self.heuristic_weight >= 1, f"heuristic weight must be 1 or more, got {self.heuristic_weight}"),
            (self.escalate_after >= 0, f"escalate after must be zero or positive, got {self.escalate_after}"),
            (self.escalated_weight >= 1, f"escalated weight must be 1 or more, got {self.escalated_weight}"),
            (self.max_expansions >= 1, f"max expansions must be at least 1, got {self.max_expansions}"),
            (self.time_limit > 0, f"time limit must be positive, got {self.time_limit}"),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigError(message)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class _Nodes:
    """Search nodes in arrays the compiled loop fills, grown by doubling: pose and cost so far (``values``: x, y,
    yaw, g) and closed-set key, parent and the primitive that led here (``links``); and the open list, a binary
    heap of (f, -g, node id) in three arrays. ``counts``: nodes, open-list entries, expansions."""

    def __init__(self, capacity: int) -> None:
        self.values = np.empty((capacity, 4))
        self.links = np.empty((capacity, 3), dtype=np.int64)
        self.heap_f, self.heap_g = np.empty(capacity), np.empty(capacity)
        self.heap_id = np.empty(capacity, dtype=np.int64)
        self.counts = np.zeros(3, dtype=np.int64)

    def tree(self) -> expansion.Tree:
        """The arrays as the compiled loop takes them (new ones after ``make_room``)."""
        return expansion.Tree(self.values, self.links, self.heap_f, self.heap_g, self.heap_id, self.counts)

    def make_room(self, more: int) -> None:
        """Room for ``more`` nodes and open-list entries."""
        nodes, entries = self.counts[0] + more, self.counts[1] + more
        if nodes > len(self.values):
            size = max(nodes, 2 * len(self.values))
            self.values = np.concatenate([self.values, np.empty((size - len(self.values), 4))])
            self.links = np.concatenate([self.links, np.empty((size - len(self.links), 3), dtype=np.int64)])
        if entries > len(self.heap_f):
            size = max(entries, 2 * len(self.heap_f))
            grow = size - len(self.heap_f)
            self.heap_f = np.concatenate([self.heap_f, np.empty(grow)])
            self.heap_g = np.concatenate([self.heap_g, np.empty(grow)])
            self.heap_id = np.concatenate([self.heap_id, np.empty(grow, dtype=np.int64)])

    def start(self, pose: tuple[float, float, float], key: int, f: float) -> None:
        """The root: node 0, the only entry of the open list."""
        self.values[0] = (*pose, 0.0)
        self.links[0] = (key, -1, -1)
        self.heap_f[0], self.heap_g[0], self.heap_id[0] = f, -0.0, 0
        self.counts[:2] = 1

    def pose(self, n: int) -> FloatArray:
        return self.values[n, :3].copy()

    def parent(self, n: int) -> int:
        return int(self.links[n, 1])

    def prim(self, n: int) -> int:
        return int(self.links[n, 2])


class _Estimate:
    """The heuristic of one plan call on successor coordinates: the straight line to the goal region, the larger
    of it and the obstacle-aware bound, plus beta, times the weight and the least cost per metre. Tables are
    flattened and padded so a lookup is integer arithmetic on the coordinates, as the closed-set keys are; the
    arithmetic is ``expansion.estimate``."""

    def __init__(self, planner: MotionPlanner, goal_xy: FloatArray, penalty: PenaltyGrid | None) -> None:
        s = planner.settings
        self._cost_per_metre = planner.cost_per_metre
        scale = s.heuristic_weight * planner.cost_per_metre
        goal = np.array([goal_xy[0], goal_xy[1], s.xy_tolerance, scale, float(s.heuristic != "none")])
        table, table_grid = np.zeros(0), np.zeros(4)
        if s.heuristic == "grid":
            bound = planner._obstacle_bound
            table = bound.flat_table(goal_xy, s.xy_tolerance)
            table_grid = np.array([bound.origin[0], bound.origin[1], bound.cell, bound.open.shape[1] + 2])
        # Without failures beta is zero everywhere: adding it would change nothing.
        beta, beta_grid = np.zeros(0), np.zeros(6)
        if penalty is not None and penalty.failures and penalty.values.any():
            beta, width, row, col = penalty.padded_over(planner.costmap.grid.extent)
            beta_grid = np.array([penalty.origin[0], penalty.origin[1], penalty.resolution, row, col, width])
        self.heuristic = expansion.Heuristic(goal, table, table_grid, beta, beta_grid)

    def weighted(self, weight: float) -> expansion.Heuristic:
        """The same heuristic with another weight."""
        goal = self.heuristic.goal.copy()
        goal[3] = weight * self._cost_per_metre
        return self.heuristic._replace(goal=goal)

    def __call__(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """Estimated cost to the goal region from map-frame points (n,) x, (n,) y on the map."""
        return expansion.estimate(
            np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(y, dtype=float), self.heuristic
        )


class MotionPlanner:
    """Plans with one primitive set on one costmap; build once, call ``plan`` for every start and goal."""

    def __init__(
        self,
        primitives: Sequence[tuple[int, MotionPrimitive]] | PrimitiveSet,
        costmap: Costmap,
        settings: PlannerSettings | None = None,
    ) -> None:
        self.costmap = costmap
        self.settings = settings or PlannerSettings()
        if isinstance(primitives, PrimitiveSet):
            self.primitives = primitives
        else:
            self.primitives = PrimitiveSet.from_pairs(primitives, costmap.sample_spacing)
        self.costs = self.primitives.costs(self.settings.cost, self.settings.turn_penalty)
        self.cost_per_metre = self.primitives.cost_per_metre(self.costs)
        if not math.isfinite(self.cost_per_metre):
            raise InputError(
                f"the library has no primitive that moves: its {len(self.primitives)} primitives all end where they "
                "start (turns in place or standing still), so no goal can be reached"
            )
        grid = costmap.grid
        # Traversability padded with blocked cells far enough that no collision sample of a successor of
        # an on-map state falls off the array, so lookups need no bounds checks.
        self._pad = math.ceil(self.primitives.reach / grid.resolution) + 2
        padded = np.pad(costmap.traversable, self._pad, constant_values=False)
        self._free = padded.ravel()
        # How far every collision sample may reach from a state in each cell and still be free: a cell centre
        # within that plus a cell diagonal has clearance at least the required one (clearance is 1-Lipschitz). A
        # primitive whose samples all lie within it of its start needs no lookups there.
        slack = costmap.clearance - costmap.required_clearance - grid.resolution * math.sqrt(2)
        self._slack = np.pad(slack, self._pad, constant_values=-1.0).ravel()
        self._reach = np.max(np.hypot(self.primitives.points[..., 0], self.primitives.points[..., 1]), axis=1)
        self._reach_all = float(self._reach.max())
        self._width = padded.shape[1]
        self._origin = (grid.origin[0] - self._pad * grid.resolution, grid.origin[1] - self._pad * grid.resolution)
        xmin, xmax, ymin, ymax = grid.extent
        self._extent = (xmin, xmax, ymin, ymax)
        self._cells = (
            math.ceil((xmax - xmin) / self.settings.xy_cell),
            math.ceil((ymax - ymin) / self.settings.xy_cell),
            self.settings.yaw_bins,
        )
        self._kept_closed_set: FloatArray | None = None
        expansion.compile_once()
        if self.settings.heuristic == "grid":
            corner_field.compile_once()
        self._px = np.ascontiguousarray(self.primitives.points[..., 0])
        self._py = np.ascontiguousarray(self.primitives.points[..., 1])
        _, ny, nb = self._cells
        self._lattice = expansion.Lattice(
            ends=np.ascontiguousarray(self.primitives.ends, dtype=float),
            costs=np.ascontiguousarray(self.costs, dtype=float),
            box=np.array(
                [
                    xmin,
                    xmax,
                    ymin,
                    ymax,
                    1.0 / self.settings.xy_cell,
                    ny,
                    nb,
                    nb / (2.0 * math.pi),
                    self._reach_all + 1e-6,
                ]
            ),  # the farthest end's reach + 1e-6: beyond any end (rounding included)
            px=self._px,
            py=self._py,
            reach=self._reach,
            free=self._free,
            slack=self._slack,
            grid=np.array([self._origin[0], self._origin[1], 1.0 / grid.resolution, self._width]),
        )

    def plan(
        self,
        start: ArrayLike,
        goal: ArrayLike,
        penalty: PenaltyGrid | None = None,
        on_progress: Callable[[int], None] | None = None,
    ) -> Plan:
        """The cheapest primitive sequence from ``start`` (x, y, yaw) to ``goal`` (x, y or x, y, yaw).

        Raises ``PlanningError`` saying why when there is none: start or goal off the map or blocked,
        goal unreachable with this library, or a search limit hit (with how close the search came).
        ``on_progress(256)`` is called after every 256 expansions, for a progress bar.
        """
        t0 = time.perf_counter()
        s = self.settings
        start_pose, goal_xy, goal_yaw = _parse_request(start, goal)
        self._check_start(start_pose[:2])
        self._check_endpoint("goal", goal_xy)
        cm = self.costmap
        start_region = int(cm.region_at(start_pose[:2]))
        # A start outside traversable space (region 0) may escape into any region: no corridor to check.
        if (
            start_region
            and cm.sample_spacing <= cm.resolution
            and start_region not in cm.regions_near(goal_xy, s.xy_tolerance)
        ):
            raise PlanningError(
                f"goal ({goal_xy[0]:.2f}, {goal_xy[1]:.2f}) cannot be reached from the start: no collision-free "
                f"corridor joins them for a robot of radius {cm.robot_radius:.2f} m"
            )
        estimate = _Estimate(self, goal_xy, penalty)
        nodes, goal_node, expansions, closest, closest_xy = self._search(
            start_pose, goal_xy, goal_yaw, estimate, t0, on_progress
        )
        if goal_node < 0:
            self._fail_exhausted(expansions, closest, closest_xy, goal_xy)
        return self._build_plan(nodes, goal_node, start_pose, goal_xy, goal_yaw, expansions, time.perf_counter() - t0)

    def _search(
        self,
        start_pose: FloatArray,
        goal_xy: FloatArray,
        goal_yaw: float | None,
        estimate: _Estimate,
        t0: float,
        on_progress: Callable[[int], None] | None,
    ) -> tuple[_Nodes, int, int, float, tuple[float, float]]:
        """The A* loop (compiled: ``expansion.run``): the nodes, the goal node (-1 if the open list ran dry), the
        expansions and the closest approach (squared distance, point); raises ``PlanningError`` at a limit."""
        s = self.settings
        sx, sy, syaw = start_pose.tolist()
        nodes = _Nodes(max(1024, 4 * len(self.primitives)))
        nodes.start((sx, sy, syaw), self._key(sx, sy, syaw), float(estimate(start_pose[:1], start_pose[1:2])[0]))
        no_heading = math.nan if goal_yaw is None else goal_yaw
        target = np.array([goal_xy[0], goal_xy[1], s.xy_tolerance**2, no_heading, s.yaw_tolerance, s.max_expansions])
        closest = np.array([math.inf, sx, sy])
        lattice, heuristic, room = self._lattice, estimate.heuristic, len(self.primitives)
        best = self._closed_set()
        pending, goal_node = -1, -1
        escalate = s.escalate_after > 0 and s.escalated_weight > s.heuristic_weight
        try:
            while True:
                code, n = expansion.run(pending, lattice, best, heuristic, target, nodes.tree(), closest)
                pending = n
                expansions = int(nodes.counts[2])
                if code == expansion.GOAL:
                    goal_node = n
                    break
                if code == expansion.EXHAUSTED:
                    break
                if code == expansion.LIMIT:
                    self._fail_limit(f"--max-expansions {s.max_expansions}", expansions, *_closest(closest), goal_xy)
                if code == expansion.CHECK:
                    if escalate and expansions >= s.escalate_after:
                        heuristic, escalate = estimate.weighted(s.escalated_weight), False
                        expansion.reweigh(heuristic, nodes.tree())
                    if time.perf_counter() - t0 > s.time_limit:
                        self._fail_limit(f"--time-limit {s.time_limit:g} s", expansions, *_closest(closest), goal_xy)
                    if on_progress is not None and expansions % 256 == 0:
                        on_progress(256)
                elif code == expansion.GROW:
                    nodes.make_room(room)
                elif code == expansion.EXACT:
                    nodes.make_room(room)
                    self._expand_exact(n, nodes, best, heuristic)
                    pending = -1
        finally:
            best[nodes.links[: nodes.counts[0], 0]] = 0.0  # every cell the search wrote holds a node
        return nodes, goal_node, int(nodes.counts[2]), *_closest(closest)

    def _expand_exact(self, n: int, nodes: _Nodes, best: FloatArray, heuristic: expansion.Heuristic) -> None:
        """Expand node ``n`` with the collision rule that needs the exact obstacle distance (``_collision_free``):
        the plan's start (node 0) or a pose outside traversable space."""
        x, y, yaw, g = nodes.values[n].tolist()
        idx, keys, g2, ex, ey, eyaw = expansion.successors(x, y, yaw, g, False, self._lattice, best)
        if idx.size == 0:
            return
        free = self._collision_free(x, y, math.cos(yaw), math.sin(yaw), idx, escape=n == 0)
        keep = np.flatnonzero(np.isin(idx, free))
        expansion.admit(n, keep, idx, keys, g2, ex, ey, eyaw, best, heuristic, nodes.tree())

    def successors(self, pose: ArrayLike) -> tuple[NDArray[np.int64], FloatArray]:
        """Indices into ``primitives`` of those whose whole path is free from ``pose`` as a plan's start (the
        escape rule applies), and their end poses."""
        x, y, yaw = (float(v) for v in np.asarray(pose, dtype=float).reshape(3))
        xmin, xmax, ymin, ymax = self._extent
        if not (xmin <= x < xmax and ymin <= y < ymax):
            return np.zeros(0, dtype=np.int64), np.zeros((0, 3))
        idx = self._collision_free(x, y, math.cos(yaw), math.sin(yaw), np.arange(len(self.primitives)), escape=True)
        return idx, se2_compose([x, y, yaw], self.primitives.ends[idx])

    def _collision_free(
        self, x: float, y: float, c: float, s: float, idx: NDArray[np.int64], escape: bool = False
    ) -> NDArray[np.int64]:
        """The primitives among ``idx`` whose collision samples, placed at pose (x, y, atan2(s, c)), are all free.
        From the plan's start (``escape``) or a pose outside traversable space, a sample may instead be no nearer
        to an obstacle than the pose (the costmap's escape rule)."""
        inv_res = 1.0 / self.costmap.resolution
        ox, oy = self._origin
        here = int((y - oy) * inv_res) * self._width + int((x - ox) * inv_res)
        slack = self._slack[here]
        if not escape and slack >= 0.0:
            if slack >= self._reach_all:
                return idx
            near = self._reach[idx] > slack  # only these may reach a blocked cell
            if not near.all():
                ok = ~near
                ok[near] = self._free[self._cell_index(*self._samples(x, y, c, s, idx[near]))].all(axis=1)
                return idx[ok]
        wx, wy = self._samples(x, y, c, s, idx)
        free = self._free[self._cell_index(wx, wy)]
        if not escape and bool(self._free[here]):
            return idx[free.all(axis=1)]
        return idx[self._escaping(x, y, wx, wy, free).all(axis=1)]

    def _samples(self, x: float, y: float, c: float, s: float, idx: NDArray[np.int64]) -> tuple[FloatArray, FloatArray]:
        """Map-frame x and y (len(idx), S) of the collision samples of the primitives ``idx`` at pose
        (x, y, atan2(s, c))."""
        px, py = (self._px, self._py) if idx.size == len(self._px) else (self._px[idx], self._py[idx])
        return x + c * px - s * py, y + s * px + c * py

    def _escaping(
        self, x: float, y: float, wx: FloatArray, wy: FloatArray, free: NDArray[np.bool_]
    ) -> NDArray[np.bool_]:
        """Which samples (wx, wy) the escape rule accepts from (x, y): free, or exactly as far from obstacles."""
        cm = self.costmap
        floor = float(cm.obstacle_distance([x, y]))
        if floor < cm.start_clearance:
            return np.zeros_like(free)
        ok = free.copy()
        # A point is at most half a cell diagonal farther from obstacles than its cell's centre, whose clearance
        # (to obstacle centres) is at least its distance to obstacle squares: most samples fail without the exact test.
        maybe = ~free & (cm.clearance_at(np.stack([wx, wy], axis=-1)) + cm.resolution / math.sqrt(2.0) >= floor)
        if maybe.any():
            ok[maybe] = cm.obstacle_distance(np.column_stack([wx[maybe], wy[maybe]])) >= floor
        return ok

    def _cell_index(self, wx: ArrayLike, wy: ArrayLike) -> NDArray[np.int64]:
        """Flat indices into the padded traversability of map-frame points."""
        inv_res = 1.0 / self.costmap.resolution
        ox, oy = self._origin
        col = ((np.asarray(wx) - ox) * inv_res).astype(np.int64)
        return ((np.asarray(wy) - oy) * inv_res).astype(np.int64) * self._width + col

    def _key(self, x: float, y: float, yaw: float) -> int:
        """Closed-set index of a pose's cell."""
        nx, ny, nb = self._cells
        xmin, _, ymin, _ = self._extent
        inv_cell = 1.0 / self.settings.xy_cell
        kx = min(max(int((x - xmin) * inv_cell), 0), nx - 1)
        ky = min(max(int((y - ymin) * inv_cell), 0), ny - 1)
        kb = int(np.rint((yaw + math.pi) * (nb / (2.0 * math.pi)))) % nb
        return (kx * ny + ky) * nb + kb

    def _closed_set(self) -> FloatArray:
        """Per closed-set cell: 0 unseen, the best cost so far while open, -1 closed; a successor is kept where it is
        unseen or cheaper than the open one. Up to ``KEPT_CLOSED_SET_BYTES`` the array is kept between searches
        (each puts back the zeros it changed): paging in a fresh one cost 1 to 2 ms on a 20 m map, as much as a
        short search. A larger one is fresh for each search (calloc pages only what it touches): kept, it would
        come to hold every page any search touched."""
        nx, ny, nb = self._cells
        if 8 * nx * ny * nb > KEPT_CLOSED_SET_BYTES:
            return np.zeros(nx * ny * nb)
        if self._kept_closed_set is None:
            self._kept_closed_set = np.zeros(nx * ny * nb)
        return self._kept_closed_set

    @cached_property
    def _obstacle_bound(self) -> ObstacleBound:
        return ObstacleBound(self.costmap, self.settings.heuristic_cell)

    def _check_start(self, xy: FloatArray) -> None:
        """A start must be traversable, or clear enough of every obstacle to escape (``Costmap.start_clearance``)."""
        cm = self.costmap
        if not bool(cm.grid.contains(xy)) or bool(cm.is_traversable(xy)):
            self._check_endpoint("start", xy)
            return
        distance = float(cm.obstacle_distance(xy))
        if distance >= cm.start_clearance:
            return
        if distance == 0:
            what = "inside an obstacle"
        elif distance < cm.robot_radius:
            what = f"in collision: the disk that holds the footprint overlaps an obstacle {distance:.3f} m away"
        else:
            what = f"too close to an obstacle: {distance:.3f} m from it"
        raise PlanningError(
            f"start ({xy[0]:.2f}, {xy[1]:.2f}) is {what}; the robot needs {cm.start_clearance:.3f} m to leave a "
            f"spot that close (radius {cm.robot_radius:.2f} m + {0.5 * cm.sample_spacing:.4f} m between collision "
            "samples)"
        )

    def _check_endpoint(self, name: str, xy: FloatArray) -> None:
        cm = self.costmap
        if not bool(cm.grid.contains(xy)):
            xmin, xmax, ymin, ymax = cm.grid.extent
            raise PlanningError(
                f"{name} ({xy[0]:.2f}, {xy[1]:.2f}) is off the map, which covers x {xmin:.2f}..{xmax:.2f} and "
                f"y {ymin:.2f}..{ymax:.2f} m"
            )
        if not bool(cm.is_traversable(xy)):
            if cm.unknown == "blocked" and int(cm.grid.value_at(xy)) == UNKNOWN:
                raise PlanningError(
                    f"{name} ({xy[0]:.2f}, {xy[1]:.2f}) is in unknown space (the map has no observation there, and "
                    "unknown cells count as blocked); pass --unknown free to plan through unknown cells"
                )
            clearance = float(cm.clearance_at(xy))
            what = "inside an obstacle" if clearance == 0 else "too close to an obstacle"
            raise PlanningError(
                f"{name} ({xy[0]:.2f}, {xy[1]:.2f}) is {what}: {clearance:.2f} m clear, the robot needs "
                f"{cm.required_clearance:.2f} m (radius {cm.robot_radius:.2f} m + {cm.margin:.2f} m check margin)"
            )

    def _fail_limit(
        self, limit: str, expansions: int, closest2: float, closest_xy: tuple[float, float], goal_xy: FloatArray
    ) -> None:
        raise PlanningError(
            f"no plan to ({goal_xy[0]:.2f}, {goal_xy[1]:.2f}) within {limit}: stopped after {expansions} expansions; "
            f"closest approach {math.sqrt(closest2):.2f} m at ({closest_xy[0]:.2f}, {closest_xy[1]:.2f}); raise the "
            "limit"
        )

    def _fail_exhausted(
        self, expansions: int, closest2: float, closest_xy: tuple[float, float], goal_xy: FloatArray
    ) -> None:
        hints = []
        turns = self.primitives.ends[:, 2]
        if not np.any(turns > 1e-3):
            hints.append("the library has no primitive that turns left")
        if not np.any(turns < -1e-3):
            hints.append("the library has no primitive that turns right")
        reason = "; ".join(hints) if hints else "every reachable state was expanded"
        raise PlanningError(
            f"goal ({goal_xy[0]:.2f}, {goal_xy[1]:.2f}) cannot be reached with this library of "
            f"{len(self.primitives)} primitives ({reason}): search exhausted after {expansions} expansions; closest "
            f"approach {math.sqrt(closest2):.2f} m at ({closest_xy[0]:.2f}, {closest_xy[1]:.2f})"
        )

    def _build_plan(
        self,
        nodes: _Nodes,
        goal_node: int,
        start_pose: FloatArray,
        goal_xy: FloatArray,
        goal_yaw: float | None,
        expansions: int,
        elapsed: float,
    ) -> Plan:
        chain = []
        n = goal_node
        while nodes.parent(n) >= 0:
            chain.append(n)
            n = nodes.parent(n)
        steps = []
        for n in reversed(chain):
            i = nodes.prim(n)
            prim = self.primitives.primitives[i]
            begin = nodes.pose(nodes.parent(n))
            steps.append(
                PlanStep(
                    cluster_id=int(self.primitives.ids[i]),
                    start_pose=begin,
                    end_pose=nodes.pose(n),
                    commands=prim.commands,
                    dt=prim.dt,
                    path=se2_compose(begin, prim.path),
                    length=float(self.primitives.lengths[i]),
                )
            )
        return Plan(
            start=start_pose,
            goal=(float(goal_xy[0]), float(goal_xy[1]), goal_yaw),
            steps=tuple(steps),
            cost=float(nodes.values[goal_node, 3]),
            expansions=expansions,
            planning_time=elapsed,
            settings=self.settings.to_dict(),
        )


def _parse_request(start: ArrayLike, goal: ArrayLike) -> tuple[FloatArray, FloatArray, float | None]:
    start_pose = np.asarray(start, dtype=float).reshape(-1)
    goal_arr = np.asarray(goal, dtype=float).reshape(-1)
    if start_pose.shape != (3,):
        raise InputError(f"start must be x y yaw, got {start_pose.tolist()}")
    if goal_arr.shape not in ((2,), (3,)):
        raise InputError(f"goal must be x y or x y yaw, got {goal_arr.tolist()}")
    if not (np.all(np.isfinite(start_pose)) and np.all(np.isfinite(goal_arr))):
        raise InputError("start and goal must be finite numbers")
    start_pose[2] = float(wrap_angle(start_pose[2]))
    goal_yaw = float(wrap_angle(goal_arr[2])) if goal_arr.shape == (3,) else None
    return start_pose, goal_arr[:2], goal_yaw


def _closest(closest: FloatArray) -> tuple[float, tuple[float, float]]:
    """The loop's closest approach as the error messages take it: squared distance, (x, y)."""
    return float(closest[0]), (float(closest[1]), float(closest[2]))
