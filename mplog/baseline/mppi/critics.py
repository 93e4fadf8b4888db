"""nav2_mppi_controller's critics: each adds a cost per sampled trajectory, vectorised over the batch.

Every critic reads the same ``CriticData`` (the sampled velocities, the trajectories they give, the local
path, how long that path is) and adds ``(term * cost_weight) ** cost_power`` to ``costs``, where ``term`` is
the critic's own measure below, as its ``score`` does in Nav2. Critics that switch on or off with the
distance to the goal use the length of the local path (``local_path_length``), as Nav2's do.

- ConstraintCritic: seconds spent above ``vx_max`` or below ``vx_min``, times the excess speed.
- CostCritic: costmap costs along every ``trajectory_point_step``-th pose until the first collision,
  ``critical_cost`` for a pose at or above ``near_collision_cost``, the cost itself otherwise (not within
  ``near_goal_distance`` of the goal), all divided by 254 and by the number of poses checked; a collision
  (lethal, or inscribed for a point, or unknown) replaces the sum by ``collision_cost``. If every
  trajectory collides the optimizer fails this cycle.
- GoalCritic (within ``threshold_to_consider`` of the goal): mean distance of the poses to the goal.
- GoalAngleCritic (within its threshold): mean heading error to the goal's heading.
- PathAlignCritic (farther than its threshold, once the batch reaches ``offset_from_furthest`` path points
  and the path is free enough): mean distance of the strided poses to the path point as far along the path
  as the pose is along the trajectory.
- PathFollowCritic (farther than its threshold): distance from each trajectory's end to the first free path
  point ``offset_from_furthest`` beyond the furthest point any trajectory reaches.
- PathAngleCritic (farther than its threshold, and only when the robot faces more than
  ``max_angle_to_furthest`` away from that point): the end heading's angle to that point.
- PreferForwardCritic (farther than its threshold): seconds of reversing times the reverse speed.
- TwirlingCritic (off by default): mean absolute yaw rate.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from mplog.baseline.local_costmap import INSCRIBED, LETHAL, NO_INFORMATION
from mplog.baseline.mppi.settings import MppiSettings
from mplog.baseline.mppi.window import RollingWindow
from mplog.geometry import FloatArray

Array = NDArray[np.float32]


@dataclass
class CriticData:
    """What the critics score (CriticData in Nav2): the batch's velocities and trajectories (B, T), the
    local path (N, 3) x, y, yaw, the robot's pose, and the costs they add to (B,)."""

    vx: Array
    wz: Array
    x: Array
    y: Array
    yaws: Array
    path: FloatArray
    pose: FloatArray
    local_path_length: float
    model_dt: float
    window: RollingWindow
    xy_goal_tolerance: float
    costs: Array = field(init=False)
    fail_flag: bool = False
    _furthest: int | None = None
    _path_valid: NDArray[np.bool_] | None = None

    def __post_init__(self) -> None:
        self.costs = np.zeros(self.x.shape[0], dtype=np.float32)

    @property
    def furthest_reached_path_point(self) -> int:
        """utils::findPathFurthestReachedPoint, once per cycle: over the batch, the furthest path point that is
        nearest a trajectory's end among the points no farther along the path than the trajectory is long."""
        if self._furthest is None:
            px, py = self.path[:, 0], self.path[:, 1]
            along = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(px), np.diff(py)))])
            length = np.hypot(np.diff(self.x, axis=1), np.diff(self.y, axis=1)).sum(axis=1)
            reachable = np.minimum(np.searchsorted(along, length, side="left"), len(px) - 1)
            d2 = (px[None, :] - self.x[:, -1:]) ** 2 + (py[None, :] - self.y[:, -1:]) ** 2
            d2 = np.where(np.arange(len(px))[None, :] <= reachable[:, None], d2, np.inf)
            self._furthest = int(np.argmin(d2, axis=1).max())
        return self._furthest

    @property
    def path_pts_valid(self) -> NDArray[np.bool_]:
        """utils::findPathCosts: for every path point but the last, whether it is free of lethal and inscribed
        cost and on the costmap."""
        if self._path_valid is None:
            cost = self.window.cost_at(self.path[:-1, :2])
            self._path_valid = (cost != LETHAL) & (cost != INSCRIBED) & (cost != NO_INFORMATION)
        return self._path_valid


def _add(data: CriticData, term: NDArray[np.floating], weight: float, power: int) -> None:
    weighted = (term * np.float32(weight)).astype(np.float32)
    data.costs += weighted**power if power > 1 else weighted


def _angle(a: Array | np.float32) -> NDArray[np.floating] | np.floating:
    """Angles wrapped to [-pi, pi)."""
    return (a + np.float32(np.pi)) % np.float32(2 * np.pi) - np.float32(np.pi)


def constraint_critic(data: CriticData, s: MppiSettings) -> None:
    c = s.constraint_critic
    excess = np.maximum(data.vx - s.vx_max, 0) + np.maximum(s.vx_min - data.vx, 0)
    _add(data, (excess * data.model_dt).sum(axis=1), c.cost_weight, c.cost_power)


def cost_critic(data: CriticData, s: MppiSettings) -> None:
    c = s.cost_critic
    step = c.trajectory_point_step
    xs, ys, yaws = data.x[:, ::step], data.y[:, ::step], data.yaws[:, ::step]
    cost = data.window.cost_at(np.stack([xs, ys], axis=-1)).astype(np.float32)
    if c.consider_footprint:
        collide = _footprint_collisions(data.window, xs, ys, yaws, cost)
    else:
        collide = (cost == LETHAL) | (cost == INSCRIBED) | (cost == NO_INFORMATION)
    collided = collide.any(axis=1)
    before = np.cumsum(collide, axis=1) == 0  # poses before the first collision
    near_goal = data.local_path_length < c.near_goal_distance
    critical = cost >= c.near_collision_cost
    per_pose = np.where(critical, np.float32(c.critical_cost), np.float32(0.0) if near_goal else cost)
    repulsive = np.where(before, per_pose, 0).sum(axis=1, dtype=np.float32)
    repulsive = np.where(collided, np.float32(c.collision_cost), repulsive)
    _add(data, repulsive / np.float32(xs.shape[1]), c.cost_weight / 254.0, c.cost_power)
    data.fail_flag = bool(collided.all())


FOOTPRINT_BLOCK = 4
"""Poses per trajectory whose footprints are laid at once before dropping the trajectories that collided."""


def _footprint_collisions(window: RollingWindow, xs: Array, ys: Array, yaws: Array, cost: Array) -> NDArray[np.bool_]:
    """(B, P) whether each pose collides with the footprint considered: unknown (off the window), or a footprint
    that touches a lethal cell or unknown space, laid only where the point's cost says it could (at or above
    the circumscribed cost).

    CostCritic::score stops a trajectory at its first collision, so a footprint is laid only for poses that
    come before every collision found so far (poses go in blocks of ``FOOTPRINT_BLOCK``): later poses cannot
    change the trajectory's cost. In a narrow aisle most sampled trajectories collide, and this saves most of
    the footprints; a pose left unchecked is marked free, which no cost reads.
    """
    circumscribed = window.circumscribed_cost
    collide: NDArray[np.bool_] = np.asarray(cost == NO_INFORMATION)
    check: NDArray[np.bool_] = np.asarray((cost >= 1) & ((cost >= circumscribed) | (circumscribed < 1)))
    steps = np.arange(cost.shape[1])
    first_unknown = np.where(collide.any(axis=1), collide.argmax(axis=1), cost.shape[1])
    check &= steps < first_unknown[:, None]
    alive: NDArray[np.bool_] = np.asarray(check.any(axis=1))
    for start in range(0, cost.shape[1], FOOTPRINT_BLOCK):
        block = slice(start, start + FOOTPRINT_BLOCK)
        need = check[:, block] & alive[:, None]
        if not need.any():
            continue
        laid = window.footprint_cost(np.stack([xs[:, block][need], ys[:, block][need], yaws[:, block][need]], -1))
        hit = np.zeros_like(need)
        hit[need] = laid < 0  # -1 lethal under an edge, -2 unknown
        collide[:, block] |= hit
        alive &= ~hit.any(axis=1)
    return collide


def goal_critic(data: CriticData, s: MppiSettings) -> None:
    c = s.goal_critic
    if data.local_path_length > c.threshold_to_consider:
        return
    gx, gy = data.path[-1, :2]
    _add(data, np.hypot(data.x - gx, data.y - gy).mean(axis=1), c.cost_weight, c.cost_power)


def goal_angle_critic(data: CriticData, s: MppiSettings) -> None:
    c = s.goal_angle_critic
    if data.local_path_length > c.threshold_to_consider:
        return
    error = np.abs(_angle(np.float32(data.path[-1, 2]) - data.yaws))
    _add(data, error.mean(axis=1), c.cost_weight, c.cost_power)


def path_align_critic(data: CriticData, s: MppiSettings) -> None:
    c = s.path_align_critic
    if data.local_path_length < c.threshold_to_consider:
        return
    reached = data.furthest_reached_path_point
    if reached < c.offset_from_furthest:
        return
    valid = data.path_pts_valid
    invalid = int(np.count_nonzero(~valid[:reached]))
    if invalid / reached > c.max_path_occupancy_ratio and invalid > 2:
        return
    path = data.path[:reached]
    along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path[:, :2], axis=0).T))]).astype(np.float32)
    xs, ys = data.x[:, :: c.trajectory_point_step], data.y[:, :: c.trajectory_point_step]
    travelled = np.cumsum(np.hypot(np.diff(xs, axis=1), np.diff(ys, axis=1)), axis=1)
    batch = xs.shape[0]
    summed = np.zeros(batch, dtype=np.float32)
    samples = np.zeros(batch, dtype=np.int64)
    point = np.zeros(batch, dtype=np.int64)
    for p in range(1, xs.shape[1]):
        point = closest_path_point(along, travelled[:, p - 1], point)
        ok = valid[point]
        d = np.hypot(path[point, 0] - xs[:, p], path[point, 1] - ys[:, p]).astype(np.float32)
        summed += np.where(ok, d, 0)
        samples += ok
    term = np.where(samples > 0, summed / np.maximum(samples, 1), 0).astype(np.float32)
    _add(data, term, c.cost_weight, c.cost_power)


def closest_path_point(
    along: NDArray[np.floating], distance: NDArray[np.floating], start: NDArray[np.int64]
) -> NDArray[np.int64]:
    """utils::findClosestPathPt for many queries: the path point whose distance along the path is nearest
    ``distance``, searching forward from ``start`` (never before it, the point after it at the least)."""
    size = len(along)
    first = np.maximum(np.searchsorted(along, distance, side="right"), start + 1)
    beyond = first >= size
    first = np.minimum(first, size - 1)
    nearer_before = distance - along[first - 1] < along[first] - distance
    return np.where(beyond, size - 1, np.where(nearer_before, first - 1, first))


def _target_index(data: CriticData, offset: int) -> int:
    return min(data.furthest_reached_path_point + offset, len(data.path) - 1)


def path_follow_critic(data: CriticData, s: MppiSettings) -> None:
    c = s.path_follow_critic
    if len(data.path) < 2 or data.local_path_length < c.threshold_to_consider:
        return
    index = _target_index(data, c.offset_from_furthest)
    last = len(data.path) - 1
    while index < last - 1 and not data.path_pts_valid[index]:
        index += 1
    px, py = data.path[index, :2]
    _add(data, np.hypot(data.x[:, -1] - px, data.y[:, -1] - py), c.cost_weight, c.cost_power)


def path_angle_critic(data: CriticData, s: MppiSettings) -> None:
    c = s.path_angle_critic
    if data.local_path_length < c.threshold_to_consider:
        return
    gx, gy = data.path[_target_index(data, c.offset_from_furthest), :2]
    x, y, yaw = data.pose
    off = abs(float(_angle(np.float32(np.arctan2(gy - y, gx - x) - yaw))))
    if c.mode == 1:
        off = min(off, np.pi - off)
    if off < c.max_angle_to_furthest:
        return
    last_yaw = data.yaws[:, -1]
    towards = np.arctan2(gy - data.y[:, -1], gx - data.x[:, -1]).astype(np.float32)
    error = np.abs(_angle(towards - last_yaw))
    if c.mode == 1:  # either way round: the point ahead or behind, whichever is nearer the heading
        error = np.minimum(error, np.float32(np.pi) - error)
    _add(data, error, c.cost_weight, c.cost_power)


def prefer_forward_critic(data: CriticData, s: MppiSettings) -> None:
    c = s.prefer_forward_critic
    if data.local_path_length < c.threshold_to_consider:
        return
    _add(data, (np.maximum(-data.vx, 0) * data.model_dt).sum(axis=1), c.cost_weight, c.cost_power)


def twirling_critic(data: CriticData, s: MppiSettings) -> None:
    c = s.twirling_critic
    if data.local_path_length < data.xy_goal_tolerance:
        return
    _add(data, np.abs(data.wz).mean(axis=1), c.cost_weight, c.cost_power)


CRITICS: dict[str, Callable[[CriticData, MppiSettings], None]] = {
    "ConstraintCritic": constraint_critic,
    "CostCritic": cost_critic,
    "GoalCritic": goal_critic,
    "GoalAngleCritic": goal_angle_critic,
    "PathAlignCritic": path_align_critic,
    "PathFollowCritic": path_follow_critic,
    "PathAngleCritic": path_angle_critic,
    "PreferForwardCritic": prefer_forward_critic,
    "TwirlingCritic": twirling_critic,
}


def score(data: CriticData, settings: MppiSettings) -> None:
    """CriticManager::evalTrajectoriesScores: the enabled critics in order, stopping once one fails."""
    for name in settings.critics:
        if data.fail_flag:
            break
        if settings.critic(name).enabled:
            CRITICS[name](data, settings)
