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
1.05 times that optimum. ``heuristic="grid"`` (the default) takes the larger of the straight line and an
obstacle-aware lower bound on a coarse grid (``mplog.planning.heuristic``, admissible by construction,
kept per goal so replanning to one goal reuses it): far fewer expansions around obstacles. The beta penalty
grid (``penalty.py``) is added to either, as the paper does, to steer the search away from places where
executions failed (see there for what that costs).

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

import heapq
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
from mplog.planning.costmap import Costmap
from mplog.planning.heuristic import ObstacleBound
from mplog.planning.penalty import PenaltyGrid
from mplog.planning.plan import Plan, PlanStep
from mplog.planning.primitive_set import CostMode, PrimitiveSet
from mplog.primitives.primitive import MotionPrimitive

HeuristicKind = Literal["euclidean", "grid", "none"]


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
            (self.max_expansions >= 1, f"max expansions must be at least 1, got {self.max_expansions}"),
            (self.time_limit > 0, f"time limit must be positive, got {self.time_limit}"),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigError(message)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class _Nodes:
    """Search nodes in Python lists (the loop reads one node at a time, where lists beat arrays): pose, cost so far,
    closed-set key, parent and the primitive that led here."""

    def __init__(self) -> None:
        self.x: list[float] = []
        self.y: list[float] = []
        self.yaw: list[float] = []
        self.g: list[float] = []
        self.key: list[int] = []
        self.parent: list[int] = []
        self.prim: list[int] = []

    def add(self, x: list, y: list, yaw: list, g: list, key: list, parent: int, prim: list) -> int:
        """Append ``len(g)`` nodes; returns the id of the first."""
        first = len(self.g)
        self.x += x
        self.y += y
        self.yaw += yaw
        self.g += g
        self.key += key
        self.parent += [parent] * len(g)
        self.prim += prim
        return first

    def pose(self, n: int) -> FloatArray:
        return np.array([self.x[n], self.y[n], self.yaw[n]])


class _Estimate:
    """The heuristic of one plan call on successor coordinates: the straight line to the goal region, the larger
    of it and the obstacle-aware bound, plus beta, times the weight and the least cost per metre. Tables are
    flattened and padded so a lookup is integer arithmetic on the coordinates, as the closed-set keys are."""

    def __init__(self, planner: MotionPlanner, goal_xy: FloatArray, penalty: PenaltyGrid | None) -> None:
        s = planner.settings
        self.scale = s.heuristic_weight * planner.cost_per_metre
        self.straight = s.heuristic != "none"
        self.gx, self.gy, self.tol = goal_xy[0], goal_xy[1], s.xy_tolerance
        self.table: FloatArray | None = None
        if s.heuristic == "grid":
            bound = planner._obstacle_bound
            self.table = bound.flat_table(goal_xy, s.xy_tolerance)
            self.t_origin, self.t_cell, self.t_width = bound.origin, bound.cell, bound.open.shape[1] + 2
        # Without failures beta is zero everywhere: adding it would change nothing.
        self.beta: FloatArray | None = None
        if penalty is not None and penalty.failures and penalty.values.any():
            self.beta, self.b_width, self.b_row, self.b_col = penalty.padded_over(planner.costmap.grid.extent)
            self.b_origin, self.b_res = penalty.origin, penalty.resolution

    def __call__(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """Estimated cost to the goal region from map-frame points (n,) x, (n,) y on the map."""
        h = np.maximum(np.hypot(x - self.gx, y - self.gy) - self.tol, 0.0) if self.straight else np.zeros(len(x))
        if self.table is not None:
            ox, oy = self.t_origin
            # On the map the quotients are positive: truncation is the floor ``ObstacleBound.cell_of`` takes.
            rows = ((y - oy) / self.t_cell).astype(np.int64)
            cols = ((x - ox) / self.t_cell).astype(np.int64)
            h = np.maximum(h, self.table[(rows + 1) * self.t_width + cols + 1])
        if self.beta is not None:
            ox, oy = self.b_origin
            rows = np.floor((y - oy) / self.b_res).astype(np.int64) + self.b_row
            cols = np.floor((x - ox) / self.b_res).astype(np.int64) + self.b_col
            h = h + self.beta[rows * self.b_width + cols]
        return self.scale * h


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
        self._px, self._py = self.primitives.points[..., 0], self.primitives.points[..., 1]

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
        """The A* loop: the nodes, the goal node (-1 if the open list ran dry), the expansions and the closest
        approach (squared distance, point); raises ``PlanningError`` at a limit."""
        s = self.settings
        # Per closed-set cell: 0 unseen, the best cost so far while open, -1 closed (calloc: lazily paged). A
        # successor is kept where it is unseen or cheaper than the open one: (best == 0) | (g < best).
        nx, ny, nb = self._cells
        best = np.zeros(nx * ny * nb)
        nodes = _Nodes()
        sx, sy, syaw = start_pose.tolist()
        root = nodes.add([sx], [sy], [syaw], [0.0], [self._key(sx, sy, syaw)], -1, [-1])
        heap: list[tuple[float, float, int]] = [(float(estimate(start_pose[:1], start_pose[1:2])[0]), 0.0, root)]
        e0, e1, e2 = (np.ascontiguousarray(self.primitives.ends[:, i]) for i in range(3))
        costs = self.costs
        xmin, xmax, ymin, ymax = self._extent
        reach = self._reach_all + 1e-6  # beyond any end (rounding included)
        inner_x0, inner_x1, inner_y0, inner_y1 = xmin + reach, xmax - reach, ymin + reach, ymax - reach
        inv_cell, bin_scale, two_pi = 1.0 / s.xy_cell, nb / (2.0 * math.pi), 2.0 * math.pi
        gx, gy = float(goal_xy[0]), float(goal_xy[1])
        tol2 = s.xy_tolerance**2
        expansions, closest, closest_xy = 0, math.inf, (sx, sy)
        goal_node = -1
        node_x, node_y, node_yaw, node_g, node_key = nodes.x, nodes.y, nodes.yaw, nodes.g, nodes.key
        pop, push = heapq.heappop, heapq.heappush
        while heap:
            _, _, n = pop(heap)
            key = node_key[n]
            if best[key] < 0.0:
                continue
            best[key] = -1.0
            expansions += 1
            x, y, yaw = node_x[n], node_y[n], node_yaw[n]
            d2 = (x - gx) ** 2 + (y - gy) ** 2
            if d2 < closest:
                closest, closest_xy = d2, (x, y)
            if d2 <= tol2 and (goal_yaw is None or abs(float(wrap_angle(yaw - goal_yaw))) <= s.yaw_tolerance):
                goal_node = n
                break
            if expansions >= s.max_expansions:
                self._fail_limit(f"--max-expansions {s.max_expansions}", expansions, closest, closest_xy, goal_xy)
            if expansions % 64 == 0:
                if time.perf_counter() - t0 > s.time_limit:
                    self._fail_limit(f"--time-limit {s.time_limit:g} s", expansions, closest, closest_xy, goal_xy)
                if on_progress is not None and expansions % 256 == 0:
                    on_progress(256)
            # Every primitive's end pose and closed-set cell at once.
            c, sn = math.cos(yaw), math.sin(yaw)
            ex = x + c * e0 - sn * e1
            ey = y + sn * e0 + c * e1
            eyaw = (yaw + e2 + math.pi) % two_pi - math.pi
            kx = ((ex - xmin) * inv_cell).astype(np.int64)
            ky = ((ey - ymin) * inv_cell).astype(np.int64)
            kb = np.rint((eyaw + math.pi) * bin_scale).astype(np.int64) % nb
            keys = (kx * ny + ky) * nb + kb
            g2 = node_g[n] + costs
            if inner_x0 <= x < inner_x1 and inner_y0 <= y < inner_y1:  # every end is on the map
                known = best[keys]
                idx = np.flatnonzero((known == 0.0) | (g2 < known))
            else:
                on_map = (ex >= xmin) & (ex < xmax) & (ey >= ymin) & (ey < ymax)
                keys[~on_map] = 0
                known = best[keys]
                idx = np.flatnonzero(on_map & ((known == 0.0) | (g2 < known)))
            if idx.size == 0:
                continue
            idx = self._collision_free(x, y, c, sn, idx, escape=n == root)
            if idx.size == 0:
                continue
            k_new = keys[idx]
            if idx.size > 1:
                # Successors in key order; of two primitives landing in one cell, the cheaper.
                order = np.lexsort((g2[idx], k_new))
                idx, k_new = idx[order], k_new[order]
                repeated = k_new[1:] == k_new[:-1]
                if repeated.any():
                    keep = np.concatenate([[True], ~repeated])
                    idx, k_new = idx[keep], k_new[keep]
            g_new, px, py = g2[idx], ex[idx], ey[idx]
            f_new = g_new + estimate(px, py)
            finite = np.isfinite(f_new)  # the grid heuristic proves some cells cannot reach the goal
            if not finite.all():
                idx, k_new, g_new, f_new = idx[finite], k_new[finite], g_new[finite], f_new[finite]
                px, py = px[finite], py[finite]
            best[k_new] = g_new
            g_list = g_new.tolist()
            first = nodes.add(px.tolist(), py.tolist(), eyaw[idx].tolist(), g_list, k_new.tolist(), n, idx.tolist())
            for j, (fj, gj) in enumerate(zip(f_new.tolist(), g_list, strict=True)):
                push(heap, (fj, -gj, first + j))
        return nodes, goal_node, expansions, closest, closest_xy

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
        while nodes.parent[n] >= 0:
            chain.append(n)
            n = nodes.parent[n]
        steps = []
        for n in reversed(chain):
            i = nodes.prim[n]
            prim = self.primitives.primitives[i]
            begin = nodes.pose(nodes.parent[n])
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
            cost=nodes.g[goal_node],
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
