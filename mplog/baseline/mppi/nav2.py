"""Nav2's navigation around the MPPI controller, as the default behaviour tree runs it.

The tree is ``navigate_to_pose_w_replanning_and_recovery.xml``; one ``cycle`` is one controller period
(20 Hz) while navigating, one behavior-server period (10 Hz) while a recovery runs:

- planning (RateController at ``replan_frequency``, 1 Hz): a new NavFn plan from the believed pose, unless
  the goal is nearby (less than ``proximity_threshold``, 4 m, of path left) and the rest of the path is
  still free (ValidatePath). A failed plan is retried once (after clearing the global costmap), then fails
  the navigation pipeline;
- FollowPath, the controller server's loop: the path handler (FeasiblePathHandler) cuts the local path from
  the plan point nearest the robot (searched ``max_robot_pose_search_dist`` along the plan) to
  ``prune_distance`` further, ending early where it leaves the local costmap; the goal checker
  (SimpleGoalChecker: within ``xy_goal_tolerance``, once the local path is shorter than
  ``path_length_tolerance``, stateful) ends the run; the progress checker (SimpleProgressChecker: move
  ``required_movement_radius`` within ``movement_time_allowance``) fails it; otherwise MPPI's command is
  sent, or zero while it finds none, until ``failure_tolerance`` seconds without a valid command fail it.
  A failed FollowPath is retried once (after clearing the local costmap), then fails the pipeline;
- recovery: the pipeline's failure runs the next of the round robin (clear both costmaps, Spin, Wait,
  BackUp; a behaviour that fails hands over to the next) and the pipeline starts again, up to
  ``number_of_retries`` (6) times; then the navigation aborts.

Clearing a costmap does nothing here: the costmaps hold the world's static ground truth, nothing to clear.
Every restart of FollowPath resets the controller (MPPIController::reset, on the controller server's goal
exit), the progress checker and the goal checker.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mplog.baseline.local_costmap import INSCRIBED, CostmapSettings, LocalCostmap
from mplog.baseline.mppi.behaviors import BackUp, Behavior, BehaviorSettings, Spin, Wait
from mplog.baseline.mppi.optimizer import Control, NoValidControl, Optimizer
from mplog.baseline.mppi.window import RollingWindow
from mplog.errors import ConfigError, PlanningError
from mplog.geometry import FloatArray, wrap_angle

RECOVERIES = ("clear costmaps", "spin", "wait", "backup")
"""The default tree's RoundRobin of recovery actions, in order."""
BEHAVIORS: dict[str, Callable[..., Behavior]] = {"spin": Spin, "wait": Wait, "backup": BackUp}

Event = Callable[[float, dict[str, Any]], None]


def nav2_costmap() -> CostmapSettings:
    """nav2_params' local costmap: 3 m x 3 m rolling, inflation_radius 0.70, cost_scaling_factor 3.0
    (the global costmap inflates the same); costmap_2d's footprint_padding 0.01."""
    return CostmapSettings(inflation_radius=0.70, cost_scaling_factor=3.0, footprint_padding=0.01, window=3.0)


@dataclass(frozen=True)
class Nav2Settings:
    """The controller server's, its plugins' and the default tree's parameters (nav2_params)."""

    failure_tolerance: float = 0.3
    min_x_velocity_threshold: float = 0.001
    min_theta_velocity_threshold: float = 0.001
    required_movement_radius: float = 0.5
    movement_time_allowance: float = 10.0
    xy_goal_tolerance: float = 0.25
    yaw_goal_tolerance: float = math.pi
    """nav2_params: 0.25; a run's goal has no heading, so any heading is accepted (see the docs)."""
    stateful: bool = True
    path_length_tolerance: float = 1.0
    prune_distance: float = 2.0
    max_robot_pose_search_dist: float = 1.5
    """The FeasiblePathHandler's default: half the local costmap's larger side."""
    replan_frequency: float = 1.0
    proximity_threshold: float = 4.0
    number_of_retries: int = 6
    costmap: CostmapSettings = field(default_factory=nav2_costmap)
    behaviors: BehaviorSettings = field(default_factory=BehaviorSettings)

    def __post_init__(self) -> None:
        for name in (
            "failure_tolerance",
            "required_movement_radius",
            "movement_time_allowance",
            "path_length_tolerance",
            "prune_distance",
            "max_robot_pose_search_dist",
            "replan_frequency",
            "proximity_threshold",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"Nav2 setting {name} must be a positive number, got {value}")
        if not (self.xy_goal_tolerance >= 0 and self.yaw_goal_tolerance >= 0 and self.number_of_retries >= 0):
            raise ConfigError("Nav2 goal tolerances and number_of_retries must be zero or positive")


@dataclass(frozen=True)
class Cycle:
    """What one cycle sends (v, w) and for how long, the state it ran in, and whether Nav2 is done (why)."""

    v: float
    w: float
    period: float
    state: str
    done: bool = False
    outcome: str = ""
    control: Control | None = None


class LocalPath:
    """The FeasiblePathHandler's view of the global plan: pruned behind the robot as it goes."""

    def __init__(self, plan: FloatArray, settings: Nav2Settings, window: RollingWindow) -> None:
        self.plan = plan
        self.settings = settings
        self.window = window
        self._start = 0

    def local(self, pose: FloatArray) -> FloatArray:
        """(N, 3) the local path from the plan point nearest ``pose`` (never behind the last one found)."""
        plan = self.plan[self._start :]
        steps = np.hypot(*np.diff(plan[:, :2], axis=0).T)
        along = np.concatenate([[0.0], np.cumsum(steps)])
        search = max(1, int(np.searchsorted(along, self.settings.max_robot_pose_search_dist, side="right")) + 1)
        near = int(np.argmin(np.hypot(*(plan[:search, :2] - pose[:2]).T)))
        if len(plan) > 1 and near == len(plan) - 1:
            near -= 1
        self._start += near
        rest = along[near:] - along[near]
        end = min(len(rest), int(np.searchsorted(rest, self.settings.prune_distance, side="right")) + 1)
        local = plan[near : near + end]
        outside = np.flatnonzero(~self.window.contains(local[:, :2]))
        return local[: outside[0]] if outside.size else local

    def remaining(self, pose: FloatArray) -> FloatArray:
        """The plan from the point nearest ``pose`` to its end (TruncatePathLocal, nothing behind)."""
        near = int(np.argmin(np.hypot(*(self.plan[:, :2] - pose[:2]).T)))
        return self.plan[near:]


def path_length(path: FloatArray) -> float:
    return float(np.hypot(*np.diff(path[:, :2], axis=0).T).sum()) if len(path) > 1 else 0.0


class Nav2:
    """The default behaviour tree over a planner, the controller server with MPPI, and the behaviours."""

    def __init__(
        self,
        settings: Nav2Settings,
        optimizer: Optimizer,
        costmap: LocalCostmap,
        make_plan: Callable[[FloatArray], FloatArray],
        controller_period: float,
        on_event: Event | None = None,
    ) -> None:
        self.settings = settings
        self.optimizer = optimizer
        self.window = optimizer.window
        self.costmap = costmap
        self.make_plan = make_plan
        self.controller_period = controller_period
        self.on_event = on_event or (lambda t, doc: None)
        self.optimizer.xy_goal_tolerance = settings.xy_goal_tolerance
        self.path: LocalPath | None = None
        self.retries = 0
        self.recoveries_run: list[str] = []
        self.controller_failures = 0
        self._recovery_index = 0
        self._tried = 0
        self._behavior: Behavior | None = None
        self._next_plan_tick: float | None = None
        self._follow_started = False
        self._follow_retry_left = 1

    # --- the tree ------------------------------------------------------------------------------------

    def cycle(self, t: float, pose: FloatArray, twist: FloatArray) -> Cycle:
        """One period at time ``t`` with the believed pose (x, y, yaw) and odometry's twist (v, w)."""
        pose = np.asarray(pose, dtype=float).reshape(3)
        if self._behavior is not None:
            return self._recover(t, pose)
        if self._next_plan_tick is None or t >= self._next_plan_tick - 1e-9:
            self._next_plan_tick = t + 1.0 / self.settings.replan_frequency
            if not self._plan(t, pose):
                return self._pipeline_failed(t, pose, "no valid plan")
        return self._follow(t, pose, twist)

    def _plan(self, t: float, pose: FloatArray) -> bool:
        """The ComputePathToPose subtree: keep the path if the goal is nearby and the path free, else plan
        (one retry after clearing the global costmap, which changes nothing here)."""
        if self.path is not None:
            rest = self.path.remaining(pose)
            free = bool((self.costmap.cost_at(rest[:, :2]) < INSCRIBED).all())
            if free and path_length(rest) < self.settings.proximity_threshold:
                return True
        for _ in range(2):
            try:
                plan = self.make_plan(pose)
            except PlanningError as exc:
                self.on_event(t, {"event": "planning failed", "reason": str(exc)})
                continue
            self.path = LocalPath(plan, self.settings, self.window)
            return True
        return False

    def _pipeline_failed(self, t: float, pose: FloatArray, why: str) -> Cycle:
        self.on_event(t, {"event": "navigation pipeline failed", "reason": why})
        self._stop_following()
        if self.retries >= self.settings.number_of_retries:
            reason = f"aborted: {why} after {self.retries} recoveries"
            self.on_event(t, {"event": "aborted", "reason": reason})
            return Cycle(0.0, 0.0, self.controller_period, "recovering", done=True, outcome=reason)
        self.retries += 1
        self._next_plan_tick = None
        self._follow_retry_left = 1
        return self._start_recovery(t, pose, tried=0)

    def _start_recovery(self, t: float, pose: FloatArray, tried: int) -> Cycle:
        """The RoundRobin's next action; one that fails at once hands over to the next, all four failing
        fails the tree."""
        period = self.settings.behaviors.period
        while tried < len(RECOVERIES):
            name = RECOVERIES[self._recovery_index % len(RECOVERIES)]
            self._recovery_index += 1
            tried += 1
            self.recoveries_run.append(name)
            self.on_event(t, {"event": "recovery", "behavior": name})
            if name == "clear costmaps":
                return Cycle(0.0, 0.0, self.controller_period, "recovering")
            self._behavior = BEHAVIORS[name](self.settings.behaviors, self.costmap, t, pose)
            self._tried = tried
            v, w, status = self._behavior.step(t, pose)
            if status == "running":
                return Cycle(v, w, period, "recovering")
            self._behavior = None
            if status == "succeeded":
                return Cycle(0.0, 0.0, period, "recovering")
            self.on_event(t, {"event": "recovery failed", "behavior": name})
        reason = "aborted: every recovery failed"
        self.on_event(t, {"event": "aborted", "reason": reason})
        return Cycle(0.0, 0.0, period, "recovering", done=True, outcome=reason)

    def _recover(self, t: float, pose: FloatArray) -> Cycle:
        assert self._behavior is not None
        period = self.settings.behaviors.period
        v, w, status = self._behavior.step(t, pose)
        if status == "running":
            return Cycle(v, w, period, "recovering")
        name = self._behavior.name
        self._behavior = None
        if status == "failed":
            self.on_event(t, {"event": "recovery failed", "behavior": name})
            return self._start_recovery(t, pose, tried=self._tried)
        return Cycle(0.0, 0.0, period, "recovering")

    # --- the controller server -----------------------------------------------------------------------

    def _start_following(self, t: float, pose: FloatArray) -> None:
        self._follow_started = True
        self._baseline_pose = pose[:2].copy()
        self._baseline_time = t
        self._last_valid_cmd = t
        self._check_xy = True

    def _stop_following(self) -> None:
        """The controller server's goal exit: the controller resets."""
        if self._follow_started:
            self.optimizer.reset()
        self._follow_started = False

    def _follow(self, t: float, pose: FloatArray, twist: FloatArray) -> Cycle:
        assert self.path is not None
        s = self.settings
        if not self._follow_started:
            self._start_following(t, pose)
        self.window.recentre(pose)
        local = self.path.local(pose)
        if len(local) == 0:
            return self._follow_failed(t, pose, "the local path is empty")
        length = path_length(local)
        if self._goal_reached(pose, length):
            self.on_event(t, {"event": "goal reached", "at": pose})
            self._stop_following()
            return Cycle(0.0, 0.0, self.controller_period, "controlling", done=True, outcome="goal reached")
        if float(np.hypot(*(pose[:2] - self._baseline_pose))) >= s.required_movement_radius:
            self._baseline_pose, self._baseline_time = pose[:2].copy(), t
        elif t - self._baseline_time > s.movement_time_allowance:
            return self._follow_failed(t, pose, "failed to make progress")
        v, w = (float(x) for x in twist)  # getThresholdedTwist
        speed = np.array([v, w]) * (np.abs([v, w]) >= [s.min_x_velocity_threshold, s.min_theta_velocity_threshold])
        try:
            control = self.optimizer.eval_control(pose, speed, local, length)
        except NoValidControl as exc:
            self.controller_failures += 1
            if t - self._last_valid_cmd > s.failure_tolerance:
                return self._follow_failed(t, pose, f"controller patience exceeded ({exc})")
            return Cycle(0.0, 0.0, self.controller_period, "controlling")
        self._last_valid_cmd = t
        return Cycle(control.v, control.w, self.controller_period, "controlling", control=control)

    def _goal_reached(self, pose: FloatArray, local_length: float) -> bool:
        """SimpleGoalChecker::isGoalReached against the plan's last pose."""
        assert self.path is not None
        s = self.settings
        if local_length > s.path_length_tolerance:
            return False
        goal = self.path.plan[-1]
        if self._check_xy:
            if float(np.hypot(*(pose[:2] - goal[:2]))) > s.xy_goal_tolerance:
                return False
            if s.stateful:
                self._check_xy = False
        return abs(float(wrap_angle(goal[2] - pose[2]))) <= s.yaw_goal_tolerance

    def _follow_failed(self, t: float, pose: FloatArray, why: str) -> Cycle:
        """FollowPath's recovery node: clear the local costmap (nothing to clear) and follow again, once."""
        self.on_event(t, {"event": "follow path failed", "reason": why})
        self._stop_following()
        if self._follow_retry_left > 0:
            self._follow_retry_left -= 1
            self.recoveries_run.append("clear local costmap")
            return Cycle(0.0, 0.0, self.controller_period, "controlling")
        return self._pipeline_failed(t, pose, why)
