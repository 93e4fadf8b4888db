"""The DWA local planner: sampling, rollouts, and the sample its scoring picks on hand-made cases."""

from __future__ import annotations

import numpy as np
import pytest

from mplog.baseline.dwa import (
    DwaPlanner,
    DwaSettings,
    OscillationFlags,
    densify,
    rollout,
    sample_velocities,
    velocity_range,
)
from mplog.baseline.local_costmap import INSCRIBED, LETHAL, LocalCostmap
from mplog.errors import ConfigError
from mplog.planning.costmap import Costmap
from mplog.robot import Robot
from mplog.world import World

JACKAL = Robot.load("jackal")


def _settings(**kw) -> DwaSettings:
    return DwaSettings.for_robot(JACKAL, 1.3, **kw)


def _floor(*boxes: dict) -> LocalCostmap:
    """A 12 m x 12 m floor with the given boxes, as the DWA's costmap."""
    world = World.from_dict({"name": "floor", "bounds": [-6.0, 6.0, -6.0, 6.0], "box": list(boxes)})
    return LocalCostmap(Costmap.from_world(world, JACKAL.footprint_radius), JACKAL.footprint)


def _line(a, b, n: int = 60) -> np.ndarray:
    return np.linspace(a, b, n)


def test_velocity_range_is_evenly_spaced_and_puts_zero_in_a_crossing_range():
    assert np.allclose(velocity_range(0.0, 1.0, 3), [0.0, 0.5, 1.0])
    assert np.allclose(velocity_range(-1.0, 1.0, 4), [-1.0, -1.0 / 3.0, 0.0, 1.0 / 3.0, 1.0])
    assert np.allclose(velocity_range(-1.0, 1.0, 3), [-1.0, 0.0, 1.0])
    assert np.allclose(velocity_range(0.4, 0.4, 20), [0.4])


def test_the_dynamic_window_is_what_one_control_period_of_acceleration_reaches():
    s = _settings()
    v, w = sample_velocities(s, (0.5, 0.2))
    dv, dw = s.acc_lim_x * s.sim_period, s.acc_lim_theta * s.sim_period
    assert np.isclose(v.min(), 0.5 - dv) and np.isclose(v.max(), 0.5 + dv)
    assert np.isclose(w.min(), 0.2 - dw) and np.isclose(w.max(), 0.2 + dw)
    assert len(v) == s.vx_samples * s.vth_samples
    w_crossing = sample_velocities(s, (0.5, 0.0))[1]
    assert len(w_crossing) == s.vx_samples * (s.vth_samples + 1) and 0.0 in w_crossing  # zero added
    at_rest = sample_velocities(s, (0.0, 0.0))[0]
    assert at_rest.min() == 0.0  # min_vel_x: no reversing


def test_for_robot_takes_the_description_speeds_and_refuses_unknown_settings():
    s = _settings()
    assert s.max_vel_x == JACKAL.max_linear_speed and np.isclose(s.max_vel_theta, JACKAL.max_angular_speed / 1.3)
    assert s.acc_lim_x == 2.5 and s.acc_lim_theta == 3.2
    slow = Robot.from_dict({**JACKAL.to_dict(), "limits": {**JACKAL.to_dict()["limits"], "max_linear_accel": 1.0}})
    assert DwaSettings.for_robot(slow).acc_lim_x == 1.0
    with pytest.raises(ConfigError, match="unknown DWA setting"):
        _settings(no_such_thing=1.0)
    with pytest.raises(ConfigError):
        _settings(sim_time=0.0)


def test_rollout_follows_the_unicycle_in_steps_of_the_granularity_and_skips_samples_too_slow_to_move():
    s = _settings()
    r = rollout(s, (1.0, 2.0, 0.0), [0.5, 0.0, 0.05], [0.0, 1.0, 0.1])
    assert len(r.v) == 2  # (0.05, 0.1) moves less than min_vel_trans and turns less than min_vel_theta
    straight = r.poses[0][r.mask[0]]
    steps = int(np.ceil(0.5 * s.sim_time / s.sim_granularity))
    assert len(straight) == steps and np.allclose(straight[0], [1.0, 2.0, 0.0])
    assert np.allclose(np.diff(straight[:, 0]), 0.5 * s.sim_time / steps) and np.allclose(straight[:, 1], 2.0)
    spin = r.poses[1][r.mask[1]]
    assert np.allclose(spin[:, :2], [1.0, 2.0]) and np.isclose(spin[-1, 2], s.sim_time * (1 - 1 / len(spin)))


def test_densify_adds_points_so_neighbours_are_at_most_the_spacing_apart():
    out = densify([[0.0, 0.0], [0.12, 0.0], [0.12, 0.01]], 0.05)
    assert np.allclose(out[:4, 0], [0.0, 0.04, 0.08, 0.12]) and np.allclose(out[-1], [0.12, 0.01])
    assert np.all(np.hypot(*np.diff(out, axis=0).T) <= 0.05 + 1e-12)


def test_on_a_straight_plan_ahead_it_drives_straight_at_the_top_of_the_window():
    dwa = DwaPlanner(_settings(), _floor())
    choice = dwa.choose((0.0, 0.0, 0.0), (0.5, 0.0), _line([0.0, 0.0], [4.0, 0.0]))
    assert choice.ok and choice.w == 0.0
    assert np.isclose(choice.v, 0.5 + 2.5 * 0.05)


def test_it_turns_towards_a_plan_that_bends_left_and_right_towards_one_that_bends_right():
    dwa = DwaPlanner(_settings(), _floor())
    for side in (1.0, -1.0):
        plan = np.concatenate([_line([0.0, 0.0], [0.5, 0.0], 10), _line([0.5, 0.0], [0.5, 3.0 * side], 60)[1:]])
        choice = dwa.choose((0.0, 0.0, 0.0), (0.3, 0.0), plan)
        assert choice.ok and np.sign(choice.w) == side


def test_a_wall_just_ahead_rules_out_the_samples_that_would_reach_it():
    # Its cells start 0.45 m ahead; at 0.125 m/s (the window's top from rest) the footprint's nose gets there.
    wall = {"center": [0.55, 0.0], "size": [0.1, 4.0, 1.0]}
    dwa = DwaPlanner(_settings(), _floor(wall))
    plan = _line([0.0, 0.0], [3.0, 0.0])  # straight through the wall: the path critics pull into it
    assert not dwa.choose((0.0, 0.0, 0.0), (0.0, 0.0), plan).ok  # from rest it may only go forward, too far
    choice = dwa.choose((0.0, 0.0, 0.0), (0.0, 0.5), plan)  # already turning: slower samples may turn away
    assert choice.ok and choice.v < 0.125
    assert np.all(dwa.costmap.footprint_cost(choice.trajectory) >= 0)
    free = DwaPlanner(_settings(), _floor()).choose((0.0, 0.0, 0.0), (0.0, 0.0), plan)
    assert free.ok and free.v == 0.125 and free.w == 0.0


def test_nothing_valid_commands_zero_with_a_negative_cost():
    boxed = [
        {"center": [0.0, 0.3], "size": [2.0, 0.2, 1.0]},
        {"center": [0.0, -0.3], "size": [2.0, 0.2, 1.0]},
    ]  # walls 0.2 m either side of the centre: the 0.45 m wide padded footprint overlaps both
    dwa = DwaPlanner(_settings(), _floor(*boxed))
    choice = dwa.choose((0.0, 0.0, 0.0), (0.0, 0.0), _line([0.0, 0.0], [3.0, 0.0]))
    assert not choice.ok and choice.v == 0.0 and choice.w == 0.0 and choice.valid == 0


def test_oscillation_flags_refuse_turning_back_until_the_robot_turned_far_enough():
    flags = OscillationFlags(reset_dist=0.05, reset_angle=0.2)
    pose = np.zeros(3)
    flags.update(pose, 0.0, 0.5, 0.1)
    assert not flags.refused(np.array([0.0]), np.array([-0.5]))[0]
    flags.update(pose, 0.0, -0.5, 0.1)  # flipped from left to right on the spot: only right now
    assert flags.refused(np.array([0.0, 0.0]), np.array([0.5, -0.5])).tolist() == [True, False]
    flags.update(np.array([0.0, 0.0, -0.1]), 0.0, -0.5, 0.1)
    assert flags.refused(np.array([0.0]), np.array([0.5]))[0]
    flags.update(np.array([0.0, 0.0, -0.25]), 0.0, -0.5, 0.1)  # turned 0.25 rad > 0.2: reset
    assert not flags.refused(np.array([0.0]), np.array([0.5]))[0]


def test_costmap_costs_are_lethal_inscribed_then_decaying():
    cm = _floor({"center": [0.0, 0.0], "size": [0.1, 0.1, 1.0]})
    assert cm.cost_at([0.0, 0.0]) == LETHAL
    assert np.isclose(cm.inscribed_radius, 0.5 * JACKAL.width + 0.01)
    assert cm.cost_at([0.2, 0.0]) == INSCRIBED
    near, far, beyond = cm.cost_at([[0.4, 0.0], [0.55, 0.0], [0.8, 0.0]])
    assert INSCRIBED > near > far > 0 and beyond == 0
    assert cm.cost_at([100.0, 0.0]) == 255


def test_footprint_cost_shortcut_agrees_with_laying_the_footprint_everywhere():
    cm = LocalCostmap(Costmap.from_world(World.load("lab"), JACKAL.footprint_radius), JACKAL.footprint)
    rng = np.random.default_rng(3)
    poses = np.column_stack([rng.uniform(-5.5, 5.5, 4000), rng.uniform(-5.5, 5.5, 4000), rng.uniform(-3, 3, 4000)])
    scale = rng.uniform(1.0, 1.2, 4000)
    fast = cm.footprint_cost(poses, scale)
    inside = np.all(np.abs(poses[:, :2]) < 5.15, axis=1)
    laid = cm._laid_footprint_cost(poses[inside], scale[inside])
    assert np.array_equal(fast[inside], laid)
    assert (fast == -1).any() and (fast == 0).any() and ((fast > 0) & (fast < INSCRIBED)).any()
