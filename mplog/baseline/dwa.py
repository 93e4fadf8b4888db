"""The DWA local planner, as ROS's dwa_local_planner chooses a velocity (one call per control cycle).

Sampling (base_local_planner's SimpleTrajectoryGenerator with ``use_dwa``): ``vx_samples`` x ``vth_samples``
evenly spaced velocities (plus zero where a range crosses it) inside the dynamic window, the velocities the
robot can reach from its measured one within one control period at its acceleration limits. A sample too
slow to move (below ``min_vel_trans`` and ``min_vel_theta``) or too fast is skipped. Each sample is held for
``sim_time`` on the nominal unicycle model (the planner knows nothing of faults), in steps of at most
``sim_granularity`` metres and ``angular_sim_granularity`` radians; a trajectory's points are the poses at
the start of each step.

Scoring (the critics of DWAPlanner, summed; any rejection discards the sample):

- oscillation: once the robot flipped between forward and backward, or between turning left and right
  while not moving forward, the opposite direction is refused until it moved ``oscillation_reset_dist`` or
  turned ``oscillation_reset_angle``;
- obstacle, ``occdist_scale`` x the highest cost under the footprint (scaled up with speed above
  ``scaling_speed``) and its centre along the trajectory; a lethal cell under an edge rejects;
- path distance, ``path_distance_bias`` x metres from the trajectory's last point to the global plan (every
  point must be reachable); goal distance, ``goal_distance_bias`` x metres from it to the local goal;
- the same two at a point ``forward_point_distance`` ahead of the robot (alignment: on the path; goal front:
  to a goal pushed that far along the robot-to-goal direction), the alignment term dropped near the goal.

Distances are wave distances on the grid (``mplog.baseline.map_grid``), in cells times the resolution, as
dwa_local_planner scales its biases by the costmap resolution. The cheapest sample wins; ties go to the
first sampled. Everything is vectorised over samples and trajectory points with numpy.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mplog.baseline.local_costmap import NO_INFORMATION, LocalCostmap
from mplog.baseline.map_grid import MapGrid
from mplog.errors import ConfigError
from mplog.geometry import FloatArray
from mplog.robot import Robot

_EPS = 1e-4
DWA_ACC_LIM_X = 2.5
"""m/s^2: dwa_local_planner's default acc_lim_x."""
DWA_ACC_LIM_THETA = 3.2
"""rad/s^2: dwa_local_planner's default acc_lim_theta."""


@dataclass(frozen=True)
class DwaSettings:
    """dwa_local_planner's parameters (its defaults, where it has them) and the robot's limits."""

    max_vel_x: float
    max_vel_trans: float
    max_vel_theta: float
    acc_lim_x: float
    acc_lim_theta: float
    min_vel_x: float = 0.0
    min_vel_trans: float = 0.1
    min_vel_theta: float = 0.4
    sim_time: float = 1.7
    sim_granularity: float = 0.025
    angular_sim_granularity: float = 0.1
    vx_samples: int = 3
    vth_samples: int = 20
    path_distance_bias: float = 32.0
    goal_distance_bias: float = 24.0
    occdist_scale: float = 0.01
    forward_point_distance: float = 0.325
    oscillation_reset_dist: float = 0.05
    oscillation_reset_angle: float = 0.2
    scaling_speed: float = 0.25
    max_scaling_factor: float = 0.2
    controller_frequency: float = 20.0
    """Hz; the dynamic window spans what the robot can reach in one period at this rate."""
    xy_goal_tolerance: float = 0.25
    latch_xy_goal_tolerance: bool = False
    trans_stopped_vel: float = 0.1
    theta_stopped_vel: float = 0.1

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if isinstance(value, bool):
                continue
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"DWA setting {name} must be a finite number of at least 0, got {value}")
        for name in ("max_vel_x", "max_vel_trans", "max_vel_theta", "sim_time", "controller_frequency"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"DWA setting {name} must be positive, got {getattr(self, name)}")
        if self.sim_granularity <= 0 or self.angular_sim_granularity <= 0:
            raise ConfigError("DWA sim_granularity and angular_sim_granularity must be positive")
        if self.vx_samples < 1 or self.vth_samples < 1:
            raise ConfigError("DWA vx_samples and vth_samples must be at least 1")

    @classmethod
    def for_robot(cls, robot: Robot, track_scale: float = 1.0, **overrides: Any) -> DwaSettings:
        """Settings with the robot description's speed limits and dwa_local_planner's acceleration limits.

        Speeds: the description's top linear and angular speed, the yaw limit divided by ``track_scale``
        (the baseline asks the robot's controller for ``track_scale`` times the yaw rate it wants, which
        must stay within the controller's limit). Accelerations: dwa_local_planner's defaults
        (``DWA_ACC_LIM_X``, ``DWA_ACC_LIM_THETA``), or the description's if lower. The description's own
        (the Jackal's controller ramps at 20 m/s^2 and 25 rad/s^2) would make the window one control period
        wide +-1 m/s, and with 3 vx samples nothing between 0 and 0.5 m/s is ever tried: the robot cannot
        creep up to a goal (the baselines page of the manual gives what that did, measured).
        """
        limits = cls(
            max_vel_x=robot.max_linear_speed,
            max_vel_trans=robot.max_linear_speed,
            max_vel_theta=robot.max_angular_speed / track_scale,
            acc_lim_x=min(DWA_ACC_LIM_X, robot.max_linear_accel),
            acc_lim_theta=min(DWA_ACC_LIM_THETA, robot.max_angular_accel / track_scale),
        )
        try:
            return replace(limits, **overrides)
        except TypeError as exc:
            raise ConfigError(f"unknown DWA setting: {exc}") from None

    @property
    def sim_period(self) -> float:
        return 1.0 / self.controller_frequency


@dataclass(frozen=True)
class Rollouts:
    """Sampled velocities and their trajectories: ``v``, ``w`` (S,), points ``poses`` (S, K, 3) valid where
    ``mask`` (S, K), ``last`` (S,) the index of each trajectory's last point."""

    v: FloatArray
    w: FloatArray
    poses: FloatArray
    mask: NDArray[np.bool_]
    last: NDArray[np.int64]

    @property
    def last_poses(self) -> FloatArray:
        return self.poses[np.arange(len(self.v)), self.last]


@dataclass(frozen=True)
class Choice:
    """What the DWA chose: the velocity (0, 0 when nothing was valid), its cost (negative: nothing valid), the
    trajectory it expects, and how many samples it scored and how many were valid."""

    v: float
    w: float
    cost: float
    trajectory: FloatArray
    samples: int
    valid: int

    @property
    def ok(self) -> bool:
        return self.cost >= 0


def velocity_range(low: float, high: float, samples: int) -> FloatArray:
    """base_local_planner's VelocityIterator: ``samples`` evenly from ``low`` to ``high``, plus 0 if the range
    crosses it between two samples; one value if the range is a point."""
    if low == high:
        return np.array([low])
    values = np.linspace(low, high, max(2, samples))
    crossing = np.flatnonzero((values[:-1] < 0) & (values[1:] > 0))
    return np.insert(values, crossing + 1, 0.0)


def sample_velocities(settings: DwaSettings, vel: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The (v, w) samples of the dynamic window around the measured velocity ``vel`` (v, w), x outer."""
    v0, w0 = (float(x) for x in np.asarray(vel, dtype=float))
    dt = settings.sim_period
    vx = velocity_range(
        max(settings.min_vel_x, v0 - settings.acc_lim_x * dt),
        min(settings.max_vel_x, v0 + settings.acc_lim_x * dt),
        settings.vx_samples,
    )
    vth = velocity_range(
        max(-settings.max_vel_theta, w0 - settings.acc_lim_theta * dt),
        min(settings.max_vel_theta, w0 + settings.acc_lim_theta * dt),
        settings.vth_samples,
    )
    v, w = np.meshgrid(vx, vth, indexing="ij")
    return v.ravel(), w.ravel()


def rollout(settings: DwaSettings, pose: ArrayLike, v: ArrayLike, w: ArrayLike) -> Rollouts:
    """Trajectories of the samples that may move, held for ``sim_time`` on the unicycle model (Euler steps)."""
    vs = np.asarray(v, dtype=float).reshape(-1)
    ws = np.asarray(w, dtype=float).reshape(-1)
    speed = np.abs(vs)
    too_slow = (speed + _EPS < settings.min_vel_trans) & (np.abs(ws) + _EPS < settings.min_vel_theta)
    too_fast = speed - _EPS > settings.max_vel_trans
    steps = np.ceil(
        np.maximum(
            speed * settings.sim_time / settings.sim_granularity,
            np.abs(ws) * settings.sim_time / settings.angular_sim_granularity,
        )
    ).astype(np.int64)
    keep = ~too_slow & ~too_fast & (steps > 0)
    vs, ws, steps = vs[keep], ws[keep], steps[keep]
    x0, y0, th0 = (float(p) for p in np.asarray(pose, dtype=float))
    k_max = int(steps.max()) if steps.size else 1
    dt = settings.sim_time / np.maximum(steps, 1)
    k = np.arange(k_max)
    theta = th0 + (ws * dt)[:, None] * k
    # Point k is the pose before step k: x_k = x0 + sum_{j<k} v cos(theta_j) dt.
    step_x = (vs * dt)[:, None] * np.cos(theta)
    step_y = (vs * dt)[:, None] * np.sin(theta)
    x = x0 + np.concatenate([np.zeros((len(vs), 1)), np.cumsum(step_x, axis=1)[:, :-1]], axis=1)
    y = y0 + np.concatenate([np.zeros((len(vs), 1)), np.cumsum(step_y, axis=1)[:, :-1]], axis=1)
    mask = k < steps[:, None]
    return Rollouts(vs, ws, np.stack([x, y, theta], axis=-1), mask, steps - 1)


class OscillationFlags:
    """base_local_planner's OscillationCostFunction for a robot that does not strafe."""

    def __init__(self, reset_dist: float, reset_angle: float) -> None:
        self.reset_dist = reset_dist
        self.reset_angle = reset_angle
        self.reset()
        self._stationary = np.zeros(3)

    def reset(self) -> None:
        self.forward_pos = self.forward_neg = self.forward_pos_only = self.forward_neg_only = False
        self.rotating_pos = self.rotating_neg = self.rot_pos_only = self.rot_neg_only = False

    def refused(self, v: FloatArray, w: FloatArray) -> NDArray[np.bool_]:
        """Which samples the flags forbid."""
        return (
            (self.forward_pos_only & (v < 0))
            | (self.forward_neg_only & (v > 0))
            | (self.rot_pos_only & (w < 0))
            | (self.rot_neg_only & (w > 0))
        )

    def update(self, pose: FloatArray, v: float, w: float, min_vel_trans: float) -> None:
        """After a valid choice: set flags on a direction flip, reset them once the robot moved far enough."""
        if self._set(v, w, min_vel_trans):
            self._stationary = np.asarray(pose, dtype=float).copy()
        if self.forward_pos_only or self.forward_neg_only or self.rot_pos_only or self.rot_neg_only:
            dx, dy = pose[0] - self._stationary[0], pose[1] - self._stationary[1]
            if dx * dx + dy * dy > self.reset_dist**2 or abs(pose[2] - self._stationary[2]) > self.reset_angle:
                self.reset()

    def _set(self, v: float, w: float, min_vel_trans: float) -> bool:
        flag = False
        if v < 0:
            if self.forward_pos:
                self.forward_neg_only = flag = True
            self.forward_pos, self.forward_neg = False, True
        if v > 0:
            if self.forward_neg:
                self.forward_pos_only = flag = True
            self.forward_neg, self.forward_pos = False, True
        if abs(v) <= min_vel_trans:
            if w < 0:
                if self.rotating_pos:
                    self.rot_neg_only = flag = True
                self.rotating_pos, self.rotating_neg = False, True
            if w > 0:
                if self.rotating_neg:
                    self.rot_pos_only = flag = True
                self.rotating_neg, self.rotating_pos = False, True
        return flag


@dataclass(frozen=True)
class TargetMaps:
    """The grid distance maps (cells) the critics read: to the plan, to the local goal, to the goal front."""

    path: FloatArray
    goal: FloatArray
    goal_front: FloatArray
    alignment: bool
    """Whether the alignment critic counts (off within ``forward_point_distance`` of the plan's end)."""


class DwaPlanner:
    """Chooses a velocity every control cycle from the pose, the measured velocity and the local plan."""

    def __init__(self, settings: DwaSettings, costmap: LocalCostmap) -> None:
        self.settings = settings
        self.costmap = costmap
        self.grid = MapGrid(costmap.costs)
        self.oscillation = OscillationFlags(settings.oscillation_reset_dist, settings.oscillation_reset_angle)
        self._cache: dict[bytes, FloatArray] = {}

    def new_plan(self) -> None:
        """A new global plan arrived (DWAPlanner::setPlan): forget the oscillation flags."""
        self.oscillation.reset()

    def choose(self, pose: ArrayLike, vel: ArrayLike, local_plan: ArrayLike) -> Choice:
        """The best velocity for the robot at ``pose`` (x, y, yaw) moving at ``vel`` (v, w), following
        ``local_plan`` (N, 2) map-frame points (the part of the global plan around the robot)."""
        pose = np.asarray(pose, dtype=float).reshape(3)
        maps = self.target_maps(pose, local_plan)
        v, w = sample_velocities(self.settings, vel)
        rollouts = rollout(self.settings, pose, v, w)
        costs = self.score(pose, rollouts, maps)
        valid = costs >= 0
        if not valid.any():
            choice = Choice(0.0, 0.0, -1.0, pose[None, :], len(v), 0)
        else:
            best = int(np.argmin(np.where(valid, costs, np.inf)))
            points = rollouts.poses[best][rollouts.mask[best]]
            v_best, w_best = float(rollouts.v[best]), float(rollouts.w[best])
            choice = Choice(v_best, w_best, float(costs[best]), points, len(v), int(valid.sum()))
            self.oscillation.update(pose, choice.v, choice.w, self.settings.min_vel_trans)
        return choice

    def score(self, pose: FloatArray, rollouts: Rollouts, maps: TargetMaps) -> FloatArray:
        """Each trajectory's total cost, or a negative number where a critic rejects it."""
        s, cm = self.settings, self.costmap
        res = cm.resolution
        n = len(rollouts.v)
        if n == 0:
            return np.zeros(0)
        poses, mask = rollouts.poses, rollouts.mask
        rejected = self.oscillation.refused(rollouts.v, rollouts.w)

        speed = np.abs(rollouts.v)
        ramp = (speed - s.scaling_speed) / max(s.max_vel_trans - s.scaling_speed, _EPS)
        scale = np.where(speed > s.scaling_speed, 1.0 + s.max_scaling_factor * ramp, 1.0)
        footprint = cm.footprint_cost(poses, scale[:, None])
        in_window = cm.window_contains(pose, poses[..., :2])
        rejected |= np.any(mask & ((footprint < 0) | ~in_window), axis=1)
        obstacle = np.max(np.where(mask, footprint, 0.0), axis=1)

        ahead = poses[..., :2] + s.forward_point_distance * np.stack([np.cos(poses[..., 2]), np.sin(poses[..., 2])], -1)
        rejected |= np.any(mask & ~cm.window_contains(pose, ahead), axis=1)
        last = rollouts.last
        rows = np.arange(n)
        cells = self.costmap.grid.cell_of(poses[..., :2])
        ahead_cells = self.costmap.grid.cell_of(ahead)

        def at(grid: FloatArray, rc: NDArray[np.int64]) -> FloatArray:
            r = np.clip(rc[..., 0], 0, grid.shape[0] - 1)
            c = np.clip(rc[..., 1], 0, grid.shape[1] - 1)
            return grid[r, c]

        path_all, goal_all = at(maps.path, cells), at(maps.goal, cells)
        blocked = self.grid.obstacle_value
        rejected |= np.any(mask & ((path_all >= blocked) | (goal_all >= blocked)), axis=1)
        total = s.occdist_scale * obstacle
        total += res * s.goal_distance_bias * at(maps.goal_front, ahead_cells)[rows, last]
        if maps.alignment:
            total += res * s.path_distance_bias * at(maps.path, ahead_cells)[rows, last]
        total += res * s.path_distance_bias * path_all[rows, last]
        total += res * s.goal_distance_bias * goal_all[rows, last]
        return np.where(rejected, -1.0, total)

    def target_maps(self, pose: FloatArray, local_plan: ArrayLike) -> TargetMaps:
        """The distance maps for a local plan seen from ``pose`` (DWAPlanner::updatePlanAndLocalCosts)."""
        plan = np.asarray(local_plan, dtype=float).reshape(-1, 2)
        end = plan[-1]
        to_goal = math.atan2(end[1] - pose[1], end[0] - pose[0])
        front = plan.copy()
        front[-1] += self.settings.forward_point_distance * np.array([math.cos(to_goal), math.sin(to_goal)])
        path_cells = self._cells_in_window(pose, plan)
        front_cells = self._cells_in_window(pose, front)
        fpd = self.settings.forward_point_distance
        return TargetMaps(
            path=self._distances(path_cells),
            goal=self._distances(path_cells[-1:]),
            goal_front=self._distances(front_cells[-1:]),
            alignment=float(np.hypot(*(end - pose[:2]))) > fpd,
        )

    def _cells_in_window(self, pose: FloatArray, plan: FloatArray) -> NDArray[np.int64]:
        """Cells of the plan (densified to the resolution) from its first point in the local window to the
        last before it leaves the window (MapGrid::setTargetCells / setLocalGoal)."""
        points = densify(plan, self.costmap.resolution)
        inside = self.costmap.window_contains(pose, points) & (self.costmap.cost_at(points) != NO_INFORMATION)
        if not inside.any():
            return np.zeros((0, 2), dtype=np.int64)
        first = int(np.argmax(inside))
        outside_after = np.flatnonzero(~inside[first:])
        stop = first + (int(outside_after[0]) if outside_after.size else len(points) - first)
        return self.costmap.grid.cell_of(points[first:stop])

    def _distances(self, cells: NDArray[np.int64]) -> FloatArray:
        key = cells.tobytes()
        if key not in self._cache:
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = self.grid.distances(cells)
        return self._cache[key]


def densify(points: ArrayLike, spacing: float) -> FloatArray:
    """The polyline ``points`` (N, 2) with points added so that neighbours are at most ``spacing`` apart
    (MapGrid::adjustPlanResolution)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) < 2:
        return points
    gaps = np.hypot(*np.diff(points, axis=0).T)
    pieces = np.where(gaps > spacing, np.ceil(gaps / spacing), 1.0).astype(np.int64)
    segment = np.repeat(np.arange(len(gaps)), pieces)
    # Within each segment the added points sit at 1/n, 2/n, ... 1 of the way from its start.
    offset = np.arange(len(segment)) - np.repeat(np.cumsum(pieces) - pieces, pieces) + 1
    fraction = (offset / pieces[segment])[:, None]
    added = points[segment] + fraction * (points[segment + 1] - points[segment])
    return np.concatenate([points[:1], added])
