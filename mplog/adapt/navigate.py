"""Adaptive navigation with motion primitives (the paper's Figure 5 loop), in the DART simulation.

Until the goal is reached or time runs out: plan from the pose the robot believes it is at (A* over the
library's enabled primitives, with the beta penalty grid), execute the plan's first primitive by replaying
its commands, observe the motion it really made, vote (``mplog.adapt.voting``: upvote, or downvote and
add or upvote a candidate; promote, disable), record failures in the penalty grid, and plan again from
the observed pose (``execution="replan"``, the default). With ``execution="paper"`` the robot drives the
plan on, primitive by primitive, and plans again only when a primitive was inconsistent with its cluster
(CCDMP), touched an obstacle, or the plan ended, as the paper executes its plans. The simulation holds
still while the planner works: replanning takes milliseconds against a primitive's second (``mplog bench
navigate``), so a real robot would plan the next primitive while driving the current one.

Stopping: after every command sample the robot checks its believed distance to the goal; it stops when
that is within the task's ``stop_tolerance`` (the stop rule every navigator gets) and then holds a zero
command for ``STOP_TIME`` seconds to come to rest.
(Stopping as well at the closest approach inside the task's tolerance saved up to 4 s of 20 in the bench
but ended runs 0.21 to 0.23 m from the goal, where a few centimetres of localization error miss it.) Plans aim at
``PlannerSettings.xy_tolerance`` (``DEFAULT_PLAN_TOLERANCE``), tighter than the task's tolerance, so that a
plan that lands at its edge still succeeds; where that search runs out of its budget (``REPLAN_EXPANSIONS``,
near the goal with long primitives it can take seconds) the navigator plans to the task's tolerance; where that
fails too it keeps to the last plan a search found (its next step, driven from where the robot is, while that is
collision-free), as a navigator follows its last path while a replan fails; with no such step it takes one greedy
step: the collision-free primitive that ends nearest the goal. Budgets are
counted in expansions, not seconds, so a run is the same on a busy or a slow machine. A robot that drifted
nearer to an obstacle than the planner can start from takes a clearing step instead (never nearer to any
obstacle; away from it first while the footprint's disk overlaps it).

Failures, laid in the penalty grid where they happened: a primitive that touched an obstacle (where the
chassis first touched), a greedy step (where the robot stood: no plan from there within the budget, or too
close to an obstacle to plan from, the spots where a degraded robot gets stuck at a door or in a corridor),
and a primitive that missed its end by more than ``failure_xy`` (where it started).

The library is updated in place (votes, members, candidates, flags, a history entry): save it to keep
what was learned.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from mplog.adapt.consistency import DEFAULT_XY, DEFAULT_YAW, ConsistencySettings, ccdmp, end_pose_error
from mplog.adapt.drive_model import fit_drive_model
from mplog.adapt.verify import observed_primitive
from mplog.adapt.voting import Case, VotingSettings, add_prediction, vote
from mplog.errors import ConfigError, PlanningError
from mplog.geometry import FloatArray, se2_compose
from mplog.localization import GroundTruth, LidarLocalizer, Localizer
from mplog.planning.astar import MotionPlanner, PlannerSettings
from mplog.planning.costmap import Costmap
from mplog.planning.penalty import DEFAULT_RADIUS, DEFAULT_STRENGTH, PenaltyGrid
from mplog.planning.plan import Plan, PlanStep
from mplog.planning.primitive_set import PrimitiveSet
from mplog.primitives.library import Library
from mplog.primitives.primitive import MotionPrimitive
from mplog.sim.rest import come_to_rest
from mplog.sim.run_result import NavigationTask, RunResult
from mplog.timeseries import Commands, Trajectory

PLANNER = "mp"
DEFAULT_PLAN_TOLERANCE = 0.15
"""Metres: plans aim this close to the goal (the task's tolerance is 0.25 m)."""
REPLAN_EXPANSIONS = 3000
"""Expansions a search may take before the navigator falls back to planning to the task's tolerance (and then
to a greedy step). The planner expands about 13,000 states a second on this 2-core machine (median over 18
random lab and open queries with a 41-cluster library; 4,300 at the slowest), so two searches and a rebuild
stay under one primitive's second; a count, unlike a clock, gives the same run on any machine."""

QUICK_WEIGHT = 1.5
"""Heuristic weight of the search that follows a failed replan (to the task's tolerance, same budget): weighted A*
trades plan cost for expansions. Measured on the first plans of 12 hard-benchmark routes (warehouse, office, lab,
open; 5 to 30 m; 41-cluster learned library): weight 1.05 took 88 to 70,610 expansions (median 7,552; 13,905 to
70,610 in the warehouse and the office), weight 1.5 took 29 to 4,361 (median 201) for plans 2 to 30% costlier
(median 8%), weight 2 took 27 to 2,946 for plans 3 to 53% costlier (median 17%). The robot replans after every
primitive, so a costlier plan costs at most one primitive's detour before the next search."""

FIRST_PLAN_EXPANSIONS = PlannerSettings().max_expansions
"""Expansions the first plan of a run may take (the robot is at rest): the planner's own default."""

PREDICT_AFTER = 2
"""Inconsistent primitives of a run before the drive model is fitted (one could be a bump)."""
PREDICT_MIN_DRIVEN = 6
"""Executed primitives the drive model needs (it has five parameters)."""
PREDICT_WINDOW = 30
"""The drive model is fitted to this many of the run's latest executed primitives."""

EXECUTIONS = ("replan", "paper")
"""How a plan is driven (``NavigatorSettings.execution``)."""

NO_CLOCK = 1e9
"""Seconds: the navigator's searches are bounded by expansions only."""


def _navigation_planner(xy_tolerance: float = DEFAULT_PLAN_TOLERANCE) -> PlannerSettings:
    return PlannerSettings(xy_tolerance=xy_tolerance, max_expansions=REPLAN_EXPANSIONS, time_limit=NO_CLOCK)


@dataclass(frozen=True)
class NavigatorSettings:
    planner: PlannerSettings = field(default_factory=_navigation_planner)
    consistency: ConsistencySettings = field(default_factory=ConsistencySettings)
    voting: VotingSettings = field(default_factory=VotingSettings)
    failure_xy: float = 1.0
    """Metres: a primitive that ends this far from where it promised is a failure for the penalty grid. Set well
    above what a capped wheel does to a one-second primitive (a 1 m/s primitive capped at 0.49 m/s misses by
    0.5 m): voting handles a robot that moves differently, the penalty grid places where moving failed, which in
    the simulation are contacts and the spots a robot cannot plan out of (both recorded without this test)."""
    penalty_strength: float = DEFAULT_STRENGTH
    penalty_radius: float = DEFAULT_RADIUS
    resolution: float = 0.05
    """Cell size (m) of the world's ground-truth grid the costmap is made from."""
    adapt: bool = True
    """Vote and adapt the library; False keeps it as it is and only replans from the observed pose (the same
    loop without the paper's adaptation, for comparison)."""
    predict: bool = False
    """Beyond the paper: once ``PREDICT_AFTER`` primitives of a run were inconsistent (and at least
    ``PREDICT_MIN_DRIVEN`` were driven), fit a drive model to the
    executed primitives and put a predicted cluster in place of every enabled one whose commands were never driven
    in the run and whose predicted motion is inconsistent with its exemplar (``mplog.adapt.drive_model``)."""
    execution: str = "replan"
    """``replan``: plan again from the observed pose after every primitive. ``paper``: the paper's execution,
    drive the plan primitive by primitive and plan again only when a primitive was inconsistent (CCDMP), touched
    an obstacle, or the plan ended."""

    def __post_init__(self) -> None:
        if self.execution not in EXECUTIONS:
            raise ConfigError(f"navigator execution must be one of {', '.join(EXECUTIONS)}, got {self.execution!r}")
        for name in ("failure_xy", "penalty_radius", "resolution"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"navigator setting {name} must be a positive number, got {value}")
        if not (math.isfinite(self.penalty_strength) and self.penalty_strength >= 0):
            raise ConfigError(f"penalty strength must be zero or positive, got {self.penalty_strength}")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["planner"] = self.planner.to_dict()
        return d


@dataclass
class _Run:
    """What the loop accumulates."""

    sent: list[tuple[float, float, float]] = field(default_factory=list)
    believed: list[tuple[float, FloatArray]] = field(default_factory=list)
    steps: list[dict[str, Any]] = field(default_factory=list)
    plans: list[dict[str, Any]] = field(default_factory=list)
    failures: list[dict[str, Any]] = field(default_factory=list)
    driven: list[tuple[MotionPrimitive, MotionPrimitive]] = field(default_factory=list)
    """(exemplar executed, observation) of every voted primitive."""
    predicted: list[int] = field(default_factory=list)
    """Clusters put in place by the drive model, and the roots they replaced."""


def run_adaptive(
    task: NavigationTask,
    library: Library,
    settings: NavigatorSettings | None = None,
    localizer: Localizer | None = None,
    log: str | Path | None = None,
    on_progress: Callable[[float], None] | None = None,
) -> RunResult:
    """Drive ``task`` with the adaptive MP navigator; ``library`` is updated in place.

    ``log`` names the run's MCAP (``mplog.sim.run_log``); ``on_progress`` gets simulated seconds.
    """
    from mplog.sim.dart_robot import SkidSteerSim

    settings = settings or NavigatorSettings()
    localizer = localizer or GroundTruth()
    wall = time.perf_counter()
    sim = SkidSteerSim(task.robot, task.world, task.faults, start=task.start)
    costmap = Costmap.from_world(task.world, task.robot.footprint_radius, settings.resolution)
    penalty = PenaltyGrid.covering(costmap.grid)
    enabled_before = [cid for cid, _ in library.enabled_exemplars()]
    clusters_before = len(library)
    state = _Run()
    lidar = isinstance(localizer, LidarLocalizer)
    if log is not None:
        from mplog.sim.run_log import RunLog

        recorder: Any = RunLog(log, task.truth(PLANNER, localizer.name), task.robot.lidar_extrinsic, lidar)
    else:
        recorder = contextlib.nullcontext()
    with recorder as run_log:
        if run_log is not None and isinstance(localizer, LidarLocalizer):
            localizer.scan_sink = run_log.scan
        end_reason, reached_at = _drive(
            task, library, settings, localizer, sim, costmap, penalty, state, run_log, on_progress
        )
        stop_from = come_to_rest(sim, state.sent, run_log)
        if run_log is not None:
            run_log.event(stop_from, {"kind": "end", "reason": end_reason})
    summary = _adaptation_summary(library, state, enabled_before, clusters_before)
    library.record("navigate", world=task.world.name, goal=list(task.goal), faults=task.faults.describe(), **summary)
    t, v, w = (np.array(c) for c in zip(*state.sent, strict=True))
    estimate = None
    if not isinstance(localizer, GroundTruth):
        estimate = Trajectory(np.array([b[0] for b in state.believed]), np.array([b[1] for b in state.believed]))
    return RunResult.from_record(
        task,
        PLANNER,
        sim.record,
        Commands(t, v, w),
        localization=localizer.name,
        estimate=estimate,
        end_reason=end_reason,
        wall_time=time.perf_counter() - wall,
        details={
            "goal_reached_at": reached_at,
            "settings": settings.to_dict(),
            "adaptation": summary,
            "steps": state.steps,
            "plans": state.plans,
            "failures": state.failures,
        },
    )


def _drive(
    task: NavigationTask,
    library: Library,
    settings: NavigatorSettings,
    localizer: Localizer,
    sim: Any,
    costmap: Costmap,
    penalty: PenaltyGrid,
    state: _Run,
    run_log: Any,
    on_progress: Callable[[float], None] | None,
) -> tuple[str, float | None]:
    """The loop; returns why it ended and when the goal was reached (None if it was not)."""
    goal = np.asarray(task.goal, dtype=float)
    before = sim.time
    pose = localizer.start(sim)
    if sim.time > before:  # the localizer let the robot stand still a moment (a first scan)
        state.sent.append((before, 0.0, 0.0))
    state.believed.append((sim.time, pose))
    if run_log is not None:
        if sim.time > before:
            run_log.command(before, 0.0, 0.0)
        run_log.states(sim.record)
        run_log.localization(sim.time, pose)
    planners: list[MotionPlanner] = []
    planned_with: tuple[int, ...] | None = None
    plan: Plan | None = None
    index = 0
    ahead: tuple[PlanStep, ...] = ()
    """The steps of the last plan a search found that are not driven yet (what a replan that fails can keep to)."""
    while True:
        distance = float(np.hypot(*(pose[:2] - goal)))
        if distance <= task.stop_tolerance:
            return "goal reached", sim.time
        if sim.time >= task.time_limit - 1e-9:
            return "time limit", None
        if plan is None or index >= len(plan.steps):
            enabled = library.enabled_exemplars()
            if not enabled:
                return "no enabled primitives left", None
            ids = tuple(cid for cid, _ in enabled)
            replan_start = time.perf_counter()
            if ids != planned_with:
                primitives = PrimitiveSet.from_pairs(enabled, costmap.sample_spacing)
                loose = replace(settings.planner, xy_tolerance=max(task.xy_tolerance, settings.planner.xy_tolerance))
                quick = replace(loose, heuristic_weight=max(QUICK_WEIGHT, loose.heuristic_weight))
                planners = [MotionPlanner(primitives, costmap, s) for s in (settings.planner, quick)]
                planned_with = ids
            try:
                plan = _plan(planners, pose, goal, penalty, first=not state.plans, ahead=ahead)
            except PlanningError as exc:
                if not state.plans:
                    raise  # before anything was driven or learned: the request itself cannot be planned
                _event(run_log, sim.time, {"kind": "no plan", "reason": str(exc)})
                return f"no plan: {exc}", None
            _record_plan(state, run_log, sim.time, plan, time.perf_counter() - replan_start)
            if plan.settings.get("greedy"):
                # Too close to an obstacle to plan from (stuck), or no plan within the budget from here: the
                # heuristic's dead end (a wall between the robot and the goal). Either way the search and the
                # greedy step should look elsewhere first.
                reason = "stuck" if plan.settings.get("clearing") else "no plan"
                _add_failure(state, penalty, settings, sim.time, pose[:2], reason, plan.steps[0].cluster_id)
            index = 0
            if not plan.steps:
                return "goal reached", sim.time
        step = plan.steps[index]
        cluster_id = step.cluster_id
        exemplar = library.cluster(cluster_id).exemplar
        start, t0 = pose, sim.time
        poses: list[FloatArray] = []
        collided = False
        stopped = ""
        for (v, w), dt in zip(step.commands, step.dt, strict=True):
            if sim.time + dt > task.time_limit + 1e-9:
                stopped = "time limit"
                break
            state.sent.append((sim.time, float(v), float(w)))
            if run_log is not None:
                run_log.command(sim.time, float(v), float(w))
            chunk = sim.step(float(v), float(w), float(dt))
            collided |= chunk.collided
            pose = localizer.pose(sim)
            poses.append(pose)
            state.believed.append((sim.time, pose))
            if run_log is not None:
                run_log.states(chunk)
                run_log.localization(sim.time, pose)
            if on_progress is not None:
                on_progress(float(dt))
            if float(np.hypot(*(pose[:2] - goal))) <= task.stop_tolerance:
                stopped = "goal reached"
                break
        record: dict[str, Any] = {
            "t_start": t0,
            "t_end": sim.time,
            "cluster_id": cluster_id,
            "start": start,
            "expected_end": se2_compose(start, exemplar.end_pose),
            "end": pose,
            "samples": len(poses),
            "collided": collided,
        }
        consistent = False
        if len(poses) == step.commands.shape[0]:
            observed = observed_primitive(step.commands, step.dt, start, np.array(poses))
            if settings.adapt:
                state.driven.append((exemplar, observed))
                outcome = vote(library, cluster_id, observed, settings.consistency, settings.voting)
                record.update(outcome.to_dict())
                error = outcome.error
                if settings.predict and outcome.case is not Case.CONSISTENT:
                    record["predicted"] = _predict(library, state, settings, cluster_id)
            else:
                error = end_pose_error(exemplar.end_pose, observed.end_pose)
                record["error"] = error
            consistent = ccdmp(exemplar.end_pose, observed.end_pose, settings.consistency)
            _record_failure(state, penalty, settings, sim, t0, record, error[0])
        elif collided:
            _record_failure(state, penalty, settings, sim, t0, record, 0.0)
        state.steps.append(record)
        _event(run_log, sim.time, {"kind": "step", **record})
        if run_log is not None:
            run_log.flush()
        if stopped:
            return stopped, sim.time if stopped == "goal reached" else None
        ahead = _ahead(plan, index, ahead)
        index += 1
        if settings.execution == "replan" or not consistent or collided:
            plan = None


def _predict(library: Library, state: _Run, settings: NavigatorSettings, current: int) -> list[int]:
    """Predicted clusters for the families never driven in this run (see ``NavigatorSettings.predict``);
    ``current`` is the cluster just voted on."""
    inconsistent = [s for s in state.steps if s.get("case") not in (None, Case.CONSISTENT.value)]
    if len(inconsistent) + 1 < PREDICT_AFTER or len(state.driven) < PREDICT_MIN_DRIVEN:
        return []
    executed = [s["cluster_id"] for s in state.steps] + [current, *state.predicted]
    driven = {library.cluster(cid).root for cid in executed if _has(library, cid)}
    never = [c for c in library.clusters if c.enabled and c.parent is None and c.id not in driven]
    if not never:
        return []
    model = fit_drive_model(library.robot, state.driven[-PREDICT_WINDOW:])
    added = []
    for cluster in never:
        path = model.predict(library.robot, cluster.exemplar)
        if ccdmp(cluster.exemplar.end_pose, path[-1], settings.consistency):
            continue
        mp = MotionPrimitive(cluster.exemplar.commands, cluster.exemplar.dt, path, source="predicted")
        added.append(add_prediction(library, cluster.id, mp, settings.voting))
    state.predicted += added
    return added


def _has(library: Library, cluster_id: int) -> bool:
    return any(c.id == cluster_id for c in library.clusters)


def _plan(
    planners: list[MotionPlanner],
    pose: FloatArray,
    goal: FloatArray,
    penalty: PenaltyGrid,
    first: bool,
    ahead: tuple[PlanStep, ...] = (),
) -> Plan:
    """A plan to the tight tolerance; failing that (within its budget) to the task's own; failing that, the next
    step of the last plan a search found (``ahead``) if it is still collision-free from here, as a navigator keeps
    its last path while a replan fails; failing that, the one collision-free primitive that ends nearest the goal
    (so the robot keeps moving and learning).

    The first plan of a run is made at rest, before anything was learned: it gets the planner's full
    budget instead of a greedy step, and if it still fails the request is at fault (a blocked goal...), so the
    ``PlanningError`` is raised.
    """
    tight, loose = planners
    try:
        return tight.plan(pose, goal, penalty=penalty)
    except PlanningError:
        pass
    try:
        return loose.plan(pose, goal, penalty=penalty)
    except PlanningError as exc:
        if first:
            patient = MotionPlanner(
                loose.primitives, loose.costmap, replace(loose.settings, max_expansions=FIRST_PLAN_EXPANSIONS)
            )
            return patient.plan(pose, goal, penalty=penalty)
        kept = _kept_plan(loose, pose, goal, ahead)
        if kept is not None:
            return replace(kept, settings={**kept.settings, "fallback": str(exc)})
        step = _greedy_plan(loose, pose, goal, penalty)
        if step is None:
            raise
        return replace(step, settings={**step.settings, "fallback": str(exc)})


def _ahead(plan: Plan, index: int, ahead: tuple[PlanStep, ...]) -> tuple[PlanStep, ...]:
    """What is left of the last searched plan once step ``index`` of ``plan`` is driven: the rest of ``plan`` if a
    search found it, the rest of ``ahead`` if ``plan`` kept to it, nothing after a greedy step."""
    if plan.settings.get("greedy"):
        return ()
    if plan.settings.get("kept"):
        return ahead[1:]
    return plan.steps[index + 1 :]


def _kept_plan(planner: MotionPlanner, pose: FloatArray, goal: FloatArray, ahead: tuple[PlanStep, ...]) -> Plan | None:
    """A one-step plan: the next step of the last searched plan, driven from ``pose`` (where the robot really is,
    not where that plan expected it), if its primitive is still enabled and collision-free from here; or None."""
    if not ahead:
        return None
    idx, ends = planner.successors(pose)
    hit = np.flatnonzero(planner.primitives.ids[idx] == ahead[0].cluster_id)
    if hit.size == 0:
        return None
    return _one_step(planner, pose, goal, int(idx[hit[0]]), ends[hit[0]], {"kept": True})


def _one_step(
    planner: MotionPlanner, pose: FloatArray, goal: FloatArray, i: int, end: FloatArray, flags: dict[str, Any]
) -> Plan:
    """The plan of primitive ``i`` of the planner's set alone, from ``pose``; ``flags`` go into its settings."""
    start = time.perf_counter()
    prims = planner.primitives
    mp = prims.primitives[i]
    step = PlanStep(
        cluster_id=int(prims.ids[i]),
        start_pose=pose,
        end_pose=end,
        commands=mp.commands,
        dt=mp.dt,
        path=se2_compose(pose, mp.path),
        length=float(prims.lengths[i]),
    )
    settings = {**planner.settings.to_dict(), **flags}
    return Plan(pose, (float(goal[0]), float(goal[1]), None), (step,), 0.0, 0, time.perf_counter() - start, settings)


def _greedy_plan(planner: MotionPlanner, pose: FloatArray, goal: FloatArray, penalty: PenaltyGrid) -> Plan | None:
    """A one-step plan: the collision-free primitive whose end is nearest the goal (penalty added), or None.

    Collision-free is the planner's rule from a start (``MotionPlanner.successors``). A robot that drifted
    closer to an obstacle than the planner can start from (``Costmap.start_clearance``) gets, as a recovery,
    the primitives that never take it nearer than it is (``_clearing``); the settings of such a plan say
    ``"clearing": True``.
    """
    idx, ends = planner.successors(pose)
    score = np.hypot(ends[:, 0] - goal[0], ends[:, 1] - goal[1])
    clearing = idx.size == 0
    if clearing:
        idx, ends, score = _clearing(planner, pose, goal)
    if idx.size == 0:
        return None
    score = score + penalty.value_at(ends[:, :2])
    best = int(np.argmin(score))
    return _one_step(planner, pose, goal, int(idx[best]), ends[best], {"greedy": True, "clearing": clearing})


def _clearing(planner: MotionPlanner, pose: FloatArray, goal: FloatArray) -> tuple[np.ndarray, FloatArray, FloatArray]:
    """Primitives that never take the robot nearer to an obstacle than it is at ``pose`` (exact distances at every
    collision sample), their end poses and scores (lower is better): towards the goal while the footprint's disk
    is clear of every obstacle, away from the nearest one while it overlaps one (the disk holds the footprint, so
    the chassis need not touch). Nothing from inside an obstacle."""
    costmap, prims = planner.costmap, planner.primitives
    x, y, yaw = (float(v) for v in np.asarray(pose, dtype=float).reshape(3))
    c, s = math.cos(yaw), math.sin(yaw)
    px, py = prims.points[..., 0], prims.points[..., 1]
    points = np.stack([x + c * px - s * py, y + s * px + c * py], axis=-1)
    here = float(costmap.obstacle_distance([x, y]))
    nearest = costmap.obstacle_distance(points).min(axis=1)
    idx = np.flatnonzero(nearest >= min(here, costmap.start_clearance)) if here > 0 else np.zeros(0, dtype=np.int64)
    ends = se2_compose([x, y, yaw], prims.ends[idx])
    if here >= costmap.robot_radius:
        score = np.hypot(ends[:, 0] - goal[0], ends[:, 1] - goal[1])
    else:
        score = -costmap.obstacle_distance(ends[:, :2])
    return idx, ends, score


def _record_plan(state: _Run, run_log: Any, t: float, plan: Plan, replan_time: float) -> None:
    entry = {
        "t": t,
        "replan_time": replan_time,
        "xy_tolerance": plan.settings.get("xy_tolerance"),
        "greedy": bool(plan.settings.get("greedy", False)),
        "clearing": bool(plan.settings.get("clearing", False)),
        "kept": bool(plan.settings.get("kept", False)),
        "steps": [s.cluster_id for s in plan.steps],
        "length": plan.length,
        "expected_duration": plan.duration,
        "planning_time": plan.planning_time,
        "expansions": plan.expansions,
        "poses": plan.poses(),
    }
    state.plans.append(entry)
    if run_log is not None:
        run_log.plan(t, t + plan.times(), plan.poses())


def _record_failure(
    state: _Run,
    penalty: PenaltyGrid,
    settings: NavigatorSettings,
    sim: Any,
    t0: float,
    record: dict[str, Any],
    error: float,
) -> None:
    """Collisions (laid where the chassis touched) and large deviations (laid where the step started: the state
    whose successor failed, as in the paper's Figure 6)."""
    if record["collided"]:
        chunk = sim.record.slice(t0, sim.time)
        where = chunk.poses[int(np.argmax(chunk.collision)), :2]
        reason = "collision"
    elif error > settings.failure_xy:
        where = np.asarray(record["start"])[:2]
        reason = "deviation"
    else:
        return
    _add_failure(state, penalty, settings, sim.time, where, reason, record["cluster_id"])


def _add_failure(
    state: _Run, penalty: PenaltyGrid, settings: NavigatorSettings, t: float, where: Any, reason: str, cluster_id: int
) -> None:
    penalty.add_failure(where, settings.penalty_strength, settings.penalty_radius)
    state.failures.append({"t": t, "reason": reason, "xy": np.asarray(where, dtype=float), "cluster_id": cluster_id})


def _event(run_log: Any, t: float, doc: dict[str, Any]) -> None:
    if run_log is not None:
        run_log.event(t, doc)


def _adaptation_summary(
    library: Library, state: _Run, enabled_before: list[int], clusters_before: int
) -> dict[str, Any]:
    """What the run did to the library, for people and reports."""
    voted = [s for s in state.steps if "case" in s]
    cases = {c.value: sum(s["case"] == c.value for s in voted) for c in Case}
    enabled_after = {cid for cid, _ in library.enabled_exemplars()}
    born = [s["candidate_id"] for s in voted if s["case"] == Case.NEW_CANDIDATE.value]
    planning = [p["replan_time"] for p in state.plans]
    return {
        "steps": len(state.steps),
        "votes": cases,
        "upvotes": cases[Case.CONSISTENT.value],
        "downvotes": len(voted) - cases[Case.CONSISTENT.value],
        "candidates_born": born,
        "candidates_promoted": [s["candidate_id"] for s in voted if s.get("promoted")],
        "clusters_disabled": sorted(set(enabled_before) - enabled_after),
        "clusters_before": clusters_before,
        "clusters_after": len(library),
        "plans": len(state.plans),
        "replan_time_max": max(planning, default=0.0),
        "replan_time_median": float(np.median(planning)) if planning else 0.0,
        "failures": len(state.failures),
        "predicted": list(state.predicted),
    }


def navigator_settings(
    plan_tolerance: float = DEFAULT_PLAN_TOLERANCE,
    consistency_xy: float = DEFAULT_XY,
    consistency_yaw: float = DEFAULT_YAW,
    promote_at: int = VotingSettings.promote_at,
    disable_at: int = VotingSettings.disable_at,
    vote_cap: int = VotingSettings.vote_cap,
    adapt: bool = True,
    execution: str = "replan",
) -> NavigatorSettings:
    """Settings from the handful of numbers the command line exposes (both checks share their thresholds)."""
    return NavigatorSettings(
        planner=_navigation_planner(plan_tolerance),
        consistency=ConsistencySettings(consistency_xy, consistency_yaw, consistency_xy, consistency_yaw),
        voting=VotingSettings(promote_at=promote_at, disable_at=disable_at, vote_cap=vote_cap),
        adapt=adapt,
        execution=execution,
    )
