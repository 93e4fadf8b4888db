"""The local planner move_base calls every control cycle, as ROS's DWAPlannerROS behaves.

It keeps the global plan, hands the DWA the part of it around the robot (base_local_planner's
transformGlobalPlan: from the first plan point within half the local window of the robot to the first one
beyond), and near the goal stops instead (LatchedStopRotateController): once the robot is within
``xy_goal_tolerance`` of the plan's last point it commands zero velocity, and the goal is reached when it
also stands still by its odometry (below ``trans_stopped_vel`` and ``theta_stopped_vel``). With
``latch_xy_goal_tolerance`` the position, once reached, counts as reached for good. Goals carry no heading
here (a run's goal is x, y), so the rotate-to-goal-heading half of that controller never has to turn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from mplog.baseline.dwa import Choice, DwaPlanner, DwaSettings
from mplog.baseline.local_costmap import LocalCostmap
from mplog.geometry import FloatArray


@dataclass(frozen=True)
class LocalCommand:
    """One cycle's answer: the velocity, whether it is valid (a failure means: zero, and replan), what made
    it (``dwa`` or ``stop``), and the DWA's choice when it ran."""

    v: float
    w: float
    ok: bool
    mode: str
    choice: Choice | None = None


class LocalPlanner:
    """Follows a global plan with the DWA and stops at its end."""

    def __init__(self, settings: DwaSettings, costmap: LocalCostmap) -> None:
        self.settings = settings
        self.costmap = costmap
        self.dwa = DwaPlanner(settings, costmap)
        self.plan = np.zeros((0, 2))
        self._latched = False

    def set_plan(self, plan: ArrayLike) -> None:
        """Take a new global plan (N, 2): forget the oscillation flags and the goal latch."""
        self.plan = np.asarray(plan, dtype=float).reshape(-1, 2)
        self.dwa.new_plan()
        self._latched = False

    def local_plan(self, pose: ArrayLike) -> FloatArray:
        """The part of the global plan the local window sees from ``pose``; empty if none of it is near."""
        pose = np.asarray(pose, dtype=float)
        threshold = 0.5 * self.costmap.settings.window
        near = np.hypot(*(self.plan - pose[:2]).T) <= threshold
        if not near.any():
            return np.zeros((0, 2))
        first = int(np.argmax(near))
        beyond = np.flatnonzero(~near[first:])
        stop = first + int(beyond[0]) + 1 if beyond.size else len(self.plan)
        return self.plan[first:stop]

    def position_reached(self, pose: ArrayLike) -> bool:
        """Within ``xy_goal_tolerance`` of the plan's end (or latched there)."""
        if self._latched and self.settings.latch_xy_goal_tolerance:
            return True
        pose = np.asarray(pose, dtype=float)
        reached = bool(np.hypot(*(self.plan[-1] - pose[:2])) <= self.settings.xy_goal_tolerance)
        self._latched |= reached
        return reached

    def goal_reached(self, pose: ArrayLike, vel: ArrayLike) -> bool:
        """At the goal position and standing still by odometry (DWAPlannerROS::isGoalReached)."""
        v, w = (abs(float(x)) for x in np.asarray(vel, dtype=float))
        stopped = v <= self.settings.trans_stopped_vel and w <= self.settings.theta_stopped_vel
        return self.position_reached(pose) and stopped

    def compute(self, pose: ArrayLike, vel: ArrayLike) -> LocalCommand:
        """This cycle's velocity (DWAPlannerROS::computeVelocityCommands)."""
        local = self.local_plan(pose)
        if len(local) == 0:
            return LocalCommand(0.0, 0.0, False, "dwa")
        if self.position_reached(pose):
            return LocalCommand(0.0, 0.0, True, "stop")
        choice = self.dwa.choose(pose, vel, local)
        return LocalCommand(choice.v, choice.w, choice.ok, "dwa", choice)
