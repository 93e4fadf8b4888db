"""move_base's control loop: plan, control, and the recovery behaviours it tries before it gives up.

One ``cycle`` per control period, as MoveBase::executeCycle runs it (planner_frequency 0, move_base's
default: the global plan is made for the goal and again whenever the local planner fails):

- planning: make a global plan from the believed pose; the robot is told to stand still meanwhile. If no
  plan comes for ``planner_patience`` seconds, recover;
- controlling: goal reached (by the robot's own belief) ends the run; otherwise the local planner's
  velocity is sent. When it finds none, zero is sent and the robot replans, unless no valid velocity came
  for ``controller_patience`` seconds: then it recovers;
- clearing: the next of move_base's default recovery behaviours, then plan again. Of those, the costmap
  resets (``conservative_reset``, ``aggressive_reset``) have nothing to clear, because the map here is the
  world's static ground truth; ``rotate_recovery`` turns the robot a full circle on the spot (rotate_recovery's
  own speed law and limits, which it reads from TrajectoryPlannerROS's parameters and so keeps their
  defaults under DWA), stopping if the footprint would hit something. After the last one move_base aborts.

move_base's oscillation timeout is off by default and is not modelled.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mplog.baseline.local_costmap import LocalCostmap
from mplog.baseline.local_planner import LocalPlanner
from mplog.errors import ConfigError, PlanningError
from mplog.geometry import FloatArray, wrap_angle

RECOVERY_BEHAVIORS = ("conservative_reset", "rotate_recovery", "aggressive_reset", "rotate_recovery")
"""move_base's default recovery behaviours, in the order it runs them."""

Event = Callable[[float, dict[str, Any]], None]


@dataclass(frozen=True)
class MoveBaseSettings:
    """move_base's and rotate_recovery's parameters, at their defaults."""

    planner_patience: float = 5.0
    controller_patience: float = 15.0
    recovery_behavior_enabled: bool = True
    rotate_acc_lim_theta: float = 3.2
    rotate_max_vel_theta: float = 1.0
    rotate_min_vel_theta: float = 0.4
    rotate_yaw_tolerance: float = 0.1
    rotate_sim_granularity: float = 0.017

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if not isinstance(value, bool) and not (math.isfinite(value) and value > 0):
                raise ConfigError(f"move_base setting {name} must be a positive number, got {value}")


@dataclass(frozen=True)
class Cycle:
    """What one cycle sends (v, w), the state it ran in, and whether move_base is done (and why)."""

    v: float
    w: float
    state: str
    done: bool = False
    outcome: str = ""


class RotateRecovery:
    """rotate_recovery: turn counter-clockwise on the spot until the heading is back where it started, past
    the opposite heading, at ``sqrt(2 * acc * angle_left)`` clamped to its speed limits."""

    def __init__(self, settings: MoveBaseSettings, costmap: LocalCostmap, pose: ArrayLike) -> None:
        self.settings = settings
        self.costmap = costmap
        self.start_yaw = float(np.asarray(pose, dtype=float)[2])
        self.half_way = False

    def step(self, pose: ArrayLike) -> tuple[float, bool]:
        """This cycle's yaw rate, and whether the behaviour has ended (turned round, or blocked)."""
        s = self.settings
        x, y, yaw = (float(p) for p in np.asarray(pose, dtype=float))
        if self.half_way:
            left = abs(float(wrap_angle(self.start_yaw - yaw)))
            if left <= s.rotate_yaw_tolerance:
                return 0.0, True
        else:
            to_opposite = abs(float(wrap_angle(self.start_yaw + math.pi - yaw)))
            left = math.pi + to_opposite
            self.half_way = to_opposite < s.rotate_yaw_tolerance
        turns = yaw + np.arange(0.0, left, s.rotate_sim_granularity)
        poses = np.stack([np.full_like(turns, x), np.full_like(turns, y), turns], axis=-1)
        if (self.costmap.footprint_cost(poses) < 0).any():
            return 0.0, True
        speed = min(max(math.sqrt(2.0 * s.rotate_acc_lim_theta * left), s.rotate_min_vel_theta), s.rotate_max_vel_theta)
        return speed, False


class MoveBase:
    """The state machine between the global planner, the local planner and the recovery behaviours."""

    def __init__(
        self,
        settings: MoveBaseSettings,
        local: LocalPlanner,
        make_plan: Callable[[FloatArray], FloatArray],
        on_event: Event | None = None,
    ) -> None:
        self.settings = settings
        self.local = local
        self.make_plan = make_plan
        self.on_event = on_event or (lambda t, doc: None)
        self.state = "planning"
        self.plans = 0
        self.local_failures = 0
        self.recoveries_run: list[str] = []
        self._started = False
        self._last_valid_plan = 0.0
        self._last_valid_control = 0.0
        self._recovery_index = 0
        self._trigger = ""
        self._rotation: RotateRecovery | None = None

    def cycle(self, t: float, pose: ArrayLike, vel: ArrayLike) -> Cycle:
        """One control period at time ``t``, with the believed pose (x, y, yaw) and odometry's twist (v, w)."""
        pose = np.asarray(pose, dtype=float).reshape(3)
        if not self._started:
            self._started = True
            self._last_valid_plan = self._last_valid_control = t
        if self.state == "planning":
            return self._plan(t, pose)
        if self.state == "controlling":
            return self._control(t, pose, vel)
        if self.state == "recovering":
            return self._rotate(t, pose)
        return self._clear(t, pose)

    def _plan(self, t: float, pose: FloatArray) -> Cycle:
        try:
            plan = self.make_plan(pose)
        except PlanningError as exc:
            self.on_event(t, {"event": "planning failed", "reason": str(exc)})
            if t > self._last_valid_plan + self.settings.planner_patience:
                self.state, self._trigger = "clearing", "planning"
            return Cycle(0.0, 0.0, "planning")
        self.local.set_plan(plan)
        self.plans += 1
        self._last_valid_plan = t
        if self._trigger == "planning":
            self._recovery_index = 0
        self.state = "controlling"
        self.on_event(t, {"event": "plan", "points": len(plan), "from": pose})
        return Cycle(0.0, 0.0, "planning")

    def _control(self, t: float, pose: FloatArray, vel: ArrayLike) -> Cycle:
        if self.local.goal_reached(pose, vel):
            self.on_event(t, {"event": "goal reached", "at": pose})
            return Cycle(0.0, 0.0, "controlling", done=True, outcome="goal reached")
        command = self.local.compute(pose, vel)
        if command.ok:
            self._last_valid_control = t
            if self._trigger == "controlling":
                self._recovery_index = 0
            return Cycle(command.v, command.w, "controlling")
        self.local_failures += 1
        if t > self._last_valid_control + self.settings.controller_patience:
            self.state, self._trigger = "clearing", "controlling"
            self.on_event(t, {"event": "no valid velocity", "for": t - self._last_valid_control})
        else:
            self._last_valid_plan = t
            self.state = "planning"
            self.on_event(t, {"event": "local planner failed; replanning"})
        return Cycle(0.0, 0.0, "controlling")

    def _clear(self, t: float, pose: FloatArray) -> Cycle:
        if not self.settings.recovery_behavior_enabled or self._recovery_index >= len(RECOVERY_BEHAVIORS):
            reason = f"aborted: no valid {'plan' if self._trigger == 'planning' else 'velocity'} after recoveries"
            self.on_event(t, {"event": "aborted", "reason": reason})
            return Cycle(0.0, 0.0, "clearing", done=True, outcome=reason)
        name = RECOVERY_BEHAVIORS[self._recovery_index]
        self._recovery_index += 1
        self.recoveries_run.append(name)
        self.on_event(t, {"event": "recovery", "behavior": name})
        if name == "rotate_recovery":
            self._rotation = RotateRecovery(self.settings, self.local.costmap, pose)
            return self._rotate(t, pose)
        self._replan(t)
        return Cycle(0.0, 0.0, "clearing")

    def _rotate(self, t: float, pose: FloatArray) -> Cycle:
        assert self._rotation is not None
        self.state = "recovering"
        w, finished = self._rotation.step(pose)
        if finished:
            self._rotation = None
            self._replan(t)
        return Cycle(0.0, w, "recovering")

    def _replan(self, t: float) -> None:
        self._last_valid_plan = t
        self.state = "planning"
