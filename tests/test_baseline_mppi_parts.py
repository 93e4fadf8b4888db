"""The MPPI baseline's parts: each critic on hand-made trajectories, the motion model, the softmax, the warm
start, the behaviours and the behaviour tree's recoveries."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from mplog.baseline.local_costmap import LocalCostmap
from mplog.baseline.mppi import critics, motion_model
from mplog.baseline.mppi.behaviors import BackUp, BehaviorSettings, Spin, Wait
from mplog.baseline.mppi.critics import CriticData, closest_path_point
from mplog.baseline.mppi.nav2 import RECOVERIES, Nav2, Nav2Settings, nav2_costmap
from mplog.baseline.mppi.optimizer import NoValidControl, Optimizer, savitzky_golay, softmax_weights
from mplog.baseline.mppi.settings import MppiSettings
from mplog.baseline.mppi.window import RollingWindow
from mplog.errors import ConfigError
from mplog.planning.costmap import Costmap
from mplog.robot import Robot
from mplog.world import World

JACKAL = Robot.load("jackal")
LAB = World.load("lab")
COSTMAP = LocalCostmap(Costmap.from_world(LAB, JACKAL.footprint_radius), JACKAL.footprint, nav2_costmap())
S = MppiSettings.for_robot(JACKAL, 1.5)
T, DT = 20, 0.05


def _window(center=(0.0, 0.0)) -> RollingWindow:
    window = RollingWindow(COSTMAP)
    window.recentre(center)
    return window


def _straight(y0: float, x0: float = 0.0, v: float = 0.5, yaw: float = 0.0, n: int = T) -> np.ndarray:
    """(n, 3) poses at constant speed v along heading yaw from (x0, y0), as the integrator would give."""
    s = v * DT * np.arange(1, n + 1)
    return np.column_stack([x0 + s * math.cos(yaw), y0 + s * math.sin(yaw), np.full(n, yaw)])


def _data(trajectories, vx=None, wz=None, path=None, pose=(0.0, 0.0, 0.0), length=None, window=None) -> CriticData:
    traj = np.asarray(trajectories, dtype=np.float32)
    b, t = traj.shape[:2]
    path = _straight(0.0, -0.2, v=1.0, n=50) if path is None else np.asarray(path, dtype=float)
    vx = np.full((b, t), 0.5, np.float32) if vx is None else np.asarray(vx, np.float32)
    wz = np.zeros((b, t), np.float32) if wz is None else np.asarray(wz, np.float32)
    length = float(np.hypot(*np.diff(path[:, :2], axis=0).T).sum()) if length is None else length
    x, y, yaw = (np.ascontiguousarray(traj[..., i]) for i in range(3))
    return CriticData(vx, wz, x, y, yaw, path, np.asarray(pose, float), length, DT, window or _window(), 0.25)


# --- critics -------------------------------------------------------------------------------------


def test_constraint_critic_charges_speed_beyond_the_limits_only():
    vx = np.array([[0.3] * T, [S.vx_max + 0.1] * T, [S.vx_min - 0.2] * T])
    data = _data([_straight(0.0)] * 3, vx=vx)
    critics.constraint_critic(data, S)
    w = S.constraint_critic.cost_weight
    assert data.costs == pytest.approx([0.0, w * 0.1 * T * DT, w * 0.2 * T * DT], rel=1e-4)


def test_cost_critic_free_space_is_free_collisions_cost_the_most_and_all_colliding_fails():
    window = _window((3.5, 0.0))  # the lab's box spans x 4.0 .. 4.6, y -0.6 .. 0.6
    free = _straight(-1.4, 3.0)  # 0.8 m from the box: beyond the 0.7 m inflation
    near = _straight(-0.95, 3.2, v=0.6)  # 0.35 m from the box's side: inflated, no footprint touches it
    into = _straight(0.0, 3.2, v=1.0)  # drives into the box
    data = _data([free, near, into], window=window, length=3.0)
    critics.cost_critic(data, S)
    c = S.cost_critic
    checked = len(range(0, T, c.trajectory_point_step))
    assert data.costs[0] == 0.0
    assert 0 < data.costs[1] < 253 * c.cost_weight / 254
    assert data.costs[2] == pytest.approx(c.collision_cost * c.cost_weight / 254 / checked, rel=1e-5)
    assert not data.fail_flag
    near_goal = _data([near], window=window, length=0.5)  # within near_goal_distance: only critical cost counts
    critics.cost_critic(near_goal, S)
    assert near_goal.costs[0] < data.costs[1]
    blocked = _data([into, into], window=window)
    critics.cost_critic(blocked, S)
    assert blocked.fail_flag


def test_cost_critic_treats_leaving_the_rolling_window_as_a_collision():
    data = _data([_straight(0.0, v=0.5), _straight(0.0, v=2.0)], length=3.0)  # 2 m/s leaves the 3 m window
    critics.cost_critic(data, S)
    assert data.costs[0] == 0.0 and data.costs[1] > 1000


def test_the_window_holds_the_maps_costs_under_it_and_nothing_beyond():
    rng = np.random.default_rng(3)
    for center in [(3.5, 0.0), (-4.6, 4.4), (9.0, -9.0)]:  # beside the box, in a corner, off the map
        window = _window(center)
        xy = np.asarray(center) + rng.uniform(-2.0, 2.0, (4000, 2))
        inside = COSTMAP.window_contains(center, xy)
        assert inside.any() and not inside.all()
        np.testing.assert_array_equal(window.contains(xy), inside)
        expected = np.where(inside, COSTMAP.cost_at(xy), 255)
        np.testing.assert_array_equal(window.cost_at(xy), expected)


def test_cost_critic_lays_footprints_only_until_a_trajectory_collides_and_costs_what_laying_all_would():
    window = _window((3.5, 0.0))
    rng = np.random.default_rng(4)
    trajectories = []
    for _ in range(60):  # from beside the box towards it, at random speeds and headings
        yaw = rng.uniform(-0.6, 0.6)
        trajectories.append(_straight(rng.uniform(-0.9, 0.9), 3.1, v=rng.uniform(0.2, 1.2), yaw=yaw))
    data = _data(trajectories, window=window, length=3.0)
    step = S.cost_critic.trajectory_point_step
    xs, ys, yaws = data.x[:, ::step], data.y[:, ::step], data.yaws[:, ::step]
    cost = window.cost_at(np.stack([xs, ys], axis=-1)).astype(np.float32)
    check = cost >= window.circumscribed_cost
    every = cost == 255
    every[check] |= window.footprint_cost(np.stack([xs[check], ys[check], yaws[check]], axis=-1)) < 0
    laid = []
    real = window.footprint_cost
    window.footprint_cost = lambda poses: laid.append(len(poses)) or real(poses)  # type: ignore[method-assign]
    found = critics._footprint_collisions(window, xs, ys, yaws, cost)
    assert 0 < every.any(axis=1).sum() < len(trajectories)  # some collide, some do not
    np.testing.assert_array_equal(found.any(axis=1), every.any(axis=1))
    np.testing.assert_array_equal(found.argmax(axis=1), every.argmax(axis=1))  # the same first collision
    assert sum(laid) < check.sum()  # poses after a collision were not laid


def test_goal_critic_pulls_towards_the_path_end_near_the_goal_only():
    path = _straight(0.0, 0.0, v=1.0, n=20)  # 0.95 m long, ends at (1, 0)
    at_goal = np.tile([1.0, 0.0, 0.0], (T, 1))
    off = np.tile([1.0, 0.3, 0.0], (T, 1))
    data = _data([at_goal, off], path=path)
    critics.goal_critic(data, S)
    assert data.costs == pytest.approx([0.0, S.goal_critic.cost_weight * 0.3], abs=1e-5)
    far = _data([at_goal, off], path=path, length=2.0)
    critics.goal_critic(far, S)
    assert not far.costs.any()


def test_goal_angle_critic_charges_the_heading_error_within_its_threshold():
    path = _straight(0.0, 0.0, v=0.2, n=5)  # 0.2 m long, heading 0
    data = _data([_straight(0.0, yaw=0.0), _straight(0.0, yaw=0.5), _straight(0.0, yaw=-3.0)], path=path)
    critics.goal_angle_critic(data, S)
    w = S.goal_angle_critic.cost_weight
    assert data.costs == pytest.approx([0.0, w * 0.5, w * 3.0], abs=1e-5)
    far = _data([_straight(0.0, yaw=0.5)], path=path, length=1.0)
    critics.goal_angle_critic(far, S)
    assert far.costs[0] == 0.0


def test_path_align_critic_charges_the_distance_from_the_path_once_the_batch_tracks_it():
    path = _straight(0.0, 0.0, v=0.5, n=56)  # points every 2.5 cm along y = 0, to the window's edge
    on = _straight(0.0, 0.0, v=0.5, n=56)
    beside = on + np.array([0.0, 0.3, 0.0])
    data = _data([on, beside], vx=np.ones((2, 56)), wz=np.zeros((2, 56)), path=path)
    critics.path_align_critic(data, S)
    w = S.path_align_critic.cost_weight
    assert data.costs[0] < 0.02 * w and data.costs[1] == pytest.approx(0.3 * w, rel=0.05)
    short = _data([_straight(0.0, v=0.05), _straight(0.3, v=0.05)], path=path)  # reaches < 20 path points
    critics.path_align_critic(short, S)
    assert not short.costs.any()


def test_closest_path_point_searches_forward_from_the_last_point():
    along = np.array([0.0, 1.0, 2.0, 3.0])
    assert closest_path_point(along, np.array([0.4, 0.6, 2.9, 9.0]), np.zeros(4, int)).tolist() == [0, 1, 3, 3]
    assert closest_path_point(along, np.array([0.4, 3.9]), np.array([2, 2])).tolist() == [2, 3]  # never behind


def test_path_follow_critic_pulls_the_end_towards_the_point_beyond_the_furthest_reached():
    path = _straight(0.0, 0.0, v=0.5, n=58)  # a point every 2.5 cm from x = 0.025, 1.425 m long
    reach = _straight(0.0, 0.0, v=1.0, n=T)  # ends at 1.0 m; 0.95 m long (its first step is not counted)
    short = _straight(0.0, 0.0, v=0.5, n=T)  # ends at 0.5 m
    data = _data([reach, short], path=path)
    critics.path_follow_critic(data, S)
    assert data.furthest_reached_path_point == 38  # the nearest point no farther along the path than 0.95 m
    target_x = 0.025 * (39 + S.path_follow_critic.offset_from_furthest)
    w = S.path_follow_critic.cost_weight
    assert data.costs == pytest.approx([w * (target_x - 1.0), w * (target_x - 0.5)], rel=1e-4)


def test_path_angle_critic_acts_only_when_the_robot_faces_away_from_the_path():
    path = _straight(0.0, 0.0, v=0.5, n=120)
    towards = _straight(0.0, 0.0, v=0.5)
    away = _straight(0.0, 0.0, v=0.5, yaw=math.pi)  # ends behind the robot, facing away from the path
    facing = _data([towards, away], path=path, pose=(0.0, 0.0, 0.0))
    critics.path_angle_critic(facing, S)
    assert not facing.costs.any()
    turned = _data([towards, away], path=path, pose=(0.0, 0.0, 2.0))  # 2 rad off the path ahead
    critics.path_angle_critic(turned, S)
    assert turned.costs[0] == pytest.approx(0.0, abs=1e-5)
    assert turned.costs[1] == pytest.approx(S.path_angle_critic.cost_weight * math.pi, rel=1e-4)


def test_prefer_forward_critic_charges_reversing_away_from_the_goal():
    vx = np.array([[0.3] * T, [-0.2] * T])
    data = _data([_straight(0.0)] * 2, vx=vx)
    critics.prefer_forward_critic(data, S)
    assert data.costs == pytest.approx([0.0, S.prefer_forward_critic.cost_weight * 0.2 * T * DT], rel=1e-5)
    near = _data([_straight(0.0)] * 2, vx=vx, length=0.3)
    critics.prefer_forward_critic(near, S)
    assert not near.costs.any()


def test_twirling_critic_charges_the_mean_yaw_rate_and_is_off_by_default():
    wz = np.array([[0.0] * T, [-0.4] * T])
    data = _data([_straight(0.0)] * 2, wz=wz)
    critics.twirling_critic(data, S)
    assert data.costs == pytest.approx([0.0, S.twirling_critic.cost_weight * 0.4], rel=1e-5)
    assert "TwirlingCritic" not in S.critics
    scored = _data([_straight(0.0)] * 2, wz=wz)
    critics.score(scored, replace(S, critics=("TwirlingCritic",)))
    assert scored.costs[1] > 0


def test_the_critic_cost_power_raises_the_weighted_term():
    vx = np.full((1, T), S.vx_max + 0.1)
    squared = replace(S, constraint_critic=replace(S.constraint_critic, cost_power=2))
    data = _data([_straight(0.0)], vx=vx)
    critics.constraint_critic(data, squared)
    assert data.costs[0] == pytest.approx((4.0 * 0.1 * T * DT) ** 2, rel=1e-4)


# --- motion model, softmax, filter, warm start ----------------------------------------------------


def test_rollouts_converge_to_the_unicycle_at_first_order():
    v, w, horizon = 0.8, 0.9, 2.8
    start = np.array([1.0, -0.5, 0.3])

    def error(dt: float) -> float:
        n = round(horizon / dt)
        x, y, yaw = motion_model.integrate(start, np.full((1, n), v, np.float32), np.full((1, n), w, np.float32), dt)
        t = dt * np.arange(1, n + 1)
        ex = start[0] + v / w * (np.sin(start[2] + w * t) - np.sin(start[2]))
        ey = start[1] - v / w * (np.cos(start[2] + w * t) - np.cos(start[2]))
        assert np.allclose(yaw[0], start[2] + w * t, atol=1e-5)
        return float(np.max(np.hypot(x[0] - ex, y[0] - ey)))

    coarse, fine = error(0.05), error(0.0125)
    assert coarse < v * w * 0.05 * horizon and fine < coarse / 3  # Euler from each step's start: first order


def test_predict_holds_accelerations_within_the_limits():
    s = replace(S, ax_max=2.0, ax_min=-1.0, az_max=3.0)
    cvx = np.array([[1.0] * 6, [-1.0] * 6], np.float32)
    cwz = np.array([[5.0] * 6, [-5.0] * 6], np.float32)
    vx, wz = motion_model.predict(s, cvx, cwz, (0.2, 0.0))
    assert np.allclose(vx[0], [0.2, 0.3, 0.4, 0.5, 0.6, 0.7])  # +ax_max * dt a step
    assert np.allclose(vx[1], [0.2, 0.15, 0.1, 0.05, 0.0, -0.05], atol=1e-6)  # braking at ax_min, even past 0
    assert np.allclose(wz[0], 0.15 * np.arange(6)) and np.allclose(wz[1], -0.15 * np.arange(6))


def test_softmax_weights_have_the_known_answer():
    weights = softmax_weights(np.array([5.0, 5.0 + 0.3 * math.log(2), 5.0 + 0.3 * math.log(4)]), 0.3)
    assert weights == pytest.approx([4 / 7, 2 / 7, 1 / 7], rel=1e-5)
    assert softmax_weights(np.array([1e6, 0.0]), 0.3) == pytest.approx([0.0, 1.0])  # no overflow


def test_savitzky_golay_keeps_lines_and_smooths_noise():
    line = np.linspace(0.0, 1.0, 30, dtype=np.float32)
    history = line[0] - (line[1] - line[0]) * np.arange(4, 0, -1, dtype=np.float32)
    smoothed = savitzky_golay(line, history, 2)
    assert np.allclose(smoothed[:-5], line[:-5], atol=1e-5) and smoothed[-1] == line[-1]
    noisy = np.random.default_rng(0).normal(0, 1, 30).astype(np.float32)
    assert np.std(np.diff(savitzky_golay(noisy, np.zeros(4, np.float32), 2))) < np.std(np.diff(noisy))
    assert np.array_equal(savitzky_golay(line[:20], history, 2), line[:20])  # too short to filter


def _optimizer(**overrides) -> Optimizer:
    settings = replace(S, **{"batch_size": 64, **overrides})
    return Optimizer(settings, _window(), np.random.default_rng(3))


def test_the_sent_command_is_the_step_after_now_and_the_sequence_shifts_for_the_next_cycle():
    opt = _optimizer()
    path = _straight(0.0, 0.0, v=0.5, n=80)
    opt.eval_control(np.zeros(3), np.zeros(2), path, 2.0)
    before = (opt.vx.copy(), opt.wz.copy())
    control = opt.eval_control(np.zeros(3), np.array([0.1, 0.0]), path, 2.0)
    assert (control.v, control.w) == (opt.vx[0], opt.wz[0]) == opt.last_command
    assert opt.vx[-1] == opt.vx[-2] and not np.array_equal(opt.vx, before[0])
    sequence = np.arange(S.time_steps, dtype=np.float32)
    opt.vx = sequence.copy()
    opt._shift()
    assert np.array_equal(opt.vx[:-1], sequence[1:]) and opt.vx[-1] == sequence[-1]


def test_the_optimizer_drives_along_a_free_path_and_fails_when_everything_collides():
    opt = _optimizer(batch_size=400)
    path = _straight(0.0, 0.0, v=0.5, n=80)
    speed = np.zeros(2)
    for _ in range(20):
        control = opt.eval_control(np.zeros(3), speed, path, 2.0)
        speed = np.array([control.v, control.w])
    assert control.v > 0.3 and abs(control.w) < 0.3
    boxed = Optimizer(replace(S, batch_size=32), _window((4.3, 0.0)), np.random.default_rng(0))
    with pytest.raises(NoValidControl):
        boxed.eval_control(np.array([4.3, 0.0, 0.0]), np.zeros(2), _straight(0.0, 4.3), 1.0)  # inside the box


def test_settings_take_the_robots_limits_and_refuse_what_nav2_refuses():
    assert (S.vx_max, S.wz_max) == (JACKAL.max_linear_speed, pytest.approx(JACKAL.max_angular_speed / 1.5))
    assert (S.ax_max, S.ax_min, S.az_max, S.vx_min) == (3.0, -3.0, 3.5, -0.35)
    assert S.cost_critic.consider_footprint and not MppiSettings().cost_critic.consider_footprint
    assert MppiSettings().batch_size == 2000 and MppiSettings().time_steps == 56
    with pytest.raises(ConfigError, match="controller period"):
        MppiSettings(controller_frequency=30.0)
    with pytest.raises(ConfigError, match="unknown MPPI critic"):
        MppiSettings(critics=("ObstaclesCritic",))
    with pytest.raises(ConfigError, match="unknown MPPI setting"):
        MppiSettings.for_robot(JACKAL, 1.5, batch=10)
    assert S.to_dict()["PathAlignCritic"]["cost_weight"] == 14.0


# --- behaviours and the tree ---------------------------------------------------------------------


def _drive(behavior, pose, period=0.1, limit=200):
    """Integrate a behaviour's commands on the unicycle until it ends; its final status and pose."""
    pose = np.asarray(pose, float)
    for k in range(limit):
        v, w, status = behavior.step(k * period, pose)
        if status != "running":
            return status, pose
        pose = pose + np.array([v * period * math.cos(pose[2]), v * period * math.sin(pose[2]), w * period])
    return "running", pose


def test_spin_backup_and_wait_do_what_nav2s_do():
    b = BehaviorSettings()
    status, pose = _drive(Spin(b, COSTMAP, 0.0, np.zeros(3)), np.zeros(3))
    assert status == "succeeded" and pose[2] == pytest.approx(1.57, abs=0.11)
    status, pose = _drive(BackUp(b, COSTMAP, 0.0, np.zeros(3)), np.zeros(3))
    assert status == "succeeded" and pose[0] == pytest.approx(-0.30, abs=0.02) and pose[1] == 0.0
    assert _drive(Wait(b, COSTMAP, 0.0, np.zeros(3)), np.zeros(3))[0] == "succeeded"
    status, _ = _drive(BackUp(b, COSTMAP, 0.0, [3.55, 0.0, math.pi]), [3.55, 0.0, math.pi])  # box behind
    assert status == "failed"


class _NeverValid:
    """An optimizer that never finds a control, to drive the tree through its recoveries."""

    def __init__(self) -> None:
        self.window = _window()
        self.xy_goal_tolerance = 0.0
        self.resets = 0

    def eval_control(self, *args):
        raise NoValidControl("never")

    def reset(self) -> None:
        self.resets += 1


def test_the_tree_retries_follow_path_then_runs_the_recoveries_and_aborts_after_six():
    plan = _straight(0.0, 0.0, v=0.5, n=80)
    events = []
    nav = Nav2(Nav2Settings(), _NeverValid(), COSTMAP, lambda pose: plan, 0.05, lambda t, d: events.append(d))
    t, pose = 0.0, np.zeros(3)
    while True:
        cycle = nav.cycle(t, pose, np.zeros(2))
        if cycle.done:
            break
        step = cycle.v * cycle.period
        pose = pose + np.array([step * math.cos(pose[2]), step * math.sin(pose[2]), cycle.w * cycle.period])
        t += cycle.period
    assert cycle.outcome.startswith("aborted") and nav.retries == 6
    ran = [r for r in nav.recoveries_run if r != "clear local costmap"]
    assert ran == [RECOVERIES[i % 4] for i in range(6)]
    assert nav.recoveries_run.count("clear local costmap") == 7  # FollowPath's own retry, once per attempt
    assert nav.optimizer.resets == 14  # the controller resets on every failed FollowPath
    assert t < 60.0  # each FollowPath gives up after failure_tolerance, the behaviours take their time
