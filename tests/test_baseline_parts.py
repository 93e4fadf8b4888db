"""The baseline's parts: wave distances, track calibration, wheel odometry, and move_base's state machine."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mplog.baseline.calibration import TrackCalibration, builtin_calibration, calibrate_track, fit_track_scale
from mplog.baseline.dwa import Choice
from mplog.baseline.local_costmap import INSCRIBED, LETHAL
from mplog.baseline.local_planner import LocalCommand
from mplog.baseline.map_grid import MapGrid
from mplog.baseline.move_base import RECOVERY_BEHAVIORS, MoveBase, MoveBaseSettings, RotateRecovery
from mplog.errors import InputError, PlanningError
from mplog.geometry import se2_to_se3
from mplog.odometry.wheel import WheelOdometry
from mplog.robot import Robot
from mplog.sim.record import SimRecord

JACKAL = Robot.load("jackal")


# --- wave distances ------------------------------------------------------------------------------


def test_wave_distances_count_4_connected_cells_and_go_round_obstacles():
    costs = np.zeros((5, 7), dtype=np.uint8)
    grid = MapGrid(costs)
    d = grid.distances([[2, 0]])
    rr, cc = np.mgrid[0:5, 0:7]
    assert np.array_equal(d, np.abs(rr - 2) + cc)  # Manhattan on an empty grid
    costs[0:4, 3] = LETHAL  # a wall with a gap in the top row
    costs[1, 5] = INSCRIBED
    d = MapGrid(costs).distances([[2, 0]])
    assert d[2, 4] == 2 + 3 + 2 + 1  # down to row 4, across the gap, back up
    assert d[1, 5] == grid.obstacle_value and d[0, 3] == grid.obstacle_value
    assert np.all(MapGrid(costs).distances(np.zeros((0, 2))) >= grid.obstacle_value)  # no target: nothing reached


def test_a_target_on_a_blocked_cell_still_starts_the_wave():
    costs = np.zeros((3, 3), dtype=np.uint8)
    costs[1, 1] = LETHAL
    d = MapGrid(costs).distances([[1, 1]])
    assert d[1, 1] == 0 and d[0, 1] == 1 and d[0, 0] == 2


# --- calibration ---------------------------------------------------------------------------------


def test_fit_track_scale_recovers_a_known_scale():
    rng = np.random.default_rng(7)
    model = rng.uniform(-2.0, 2.0, 40)
    achieved = model / 1.37 + rng.normal(0.0, 0.002, 40)
    assert fit_track_scale(model, achieved) == pytest.approx(1.37, rel=2e-3)
    with pytest.raises(InputError):
        fit_track_scale(model, -achieved)  # turning the other way: no scale explains it
    with pytest.raises(InputError):
        fit_track_scale([], [])


def test_the_healthy_jackal_turns_less_than_its_wheels_say_and_the_shipped_calibration_is_reproducible(tmp_path):
    fresh = calibrate_track(JACKAL, speeds=(0.0, 0.5), turn_rates=(1.0,))
    ratios = [s.achieved_yaw_rate / s.commanded_yaw_rate for s in fresh.samples]
    # The scrubbing skid steer: measured 0.673 and 0.676 with isotropic tyres (0.76 under DART's friction
    # pyramid), track scale 1.483 (the real Jackal's controller uses 1.5).
    assert all(0.66 < r < 0.69 for r in ratios)
    assert 1.45 < fresh.track_scale < 1.52 and fresh.encoder_track_scale == pytest.approx(fresh.track_scale, 1e-3)
    shipped = builtin_calibration(JACKAL)
    assert shipped is not None and shipped.fits(JACKAL)
    full = calibrate_track(JACKAL)
    assert full.track_scale == pytest.approx(shipped.track_scale, rel=1e-9)
    again = TrackCalibration.load(full.save(tmp_path / "c.json"))
    assert again.track_scale == full.track_scale and again.samples == full.samples and again.fits(JACKAL)


def test_a_calibration_is_only_used_for_the_robot_it_was_measured_on(tmp_path):
    other = Robot.from_dict({**JACKAL.to_dict(), "kinematics": {**JACKAL.to_dict()["kinematics"], "track_width": 0.4}})
    assert builtin_calibration(other) is None
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "mplog.calibration", "version": 1, "robot": "x"}))
    with pytest.raises(InputError, match="malformed"):
        TrackCalibration.load(bad)


# --- wheel odometry ------------------------------------------------------------------------------


def _record(t: np.ndarray, left: np.ndarray, right: np.ndarray) -> SimRecord:
    speeds = np.column_stack([left, right, left, right])
    poses = se2_to_se3(np.zeros((len(t), 3)))
    return SimRecord(t, poses, speeds, speeds, np.zeros(len(t), dtype=bool))


def test_wheel_odometry_integrates_the_encoders_on_the_calibrated_track():
    r = JACKAL.wheel_radius
    t = np.linspace(0.0, 2.0, 201)
    odom = WheelOdometry(JACKAL, 1.5, (1.0, 2.0, 0.0))
    odom.update(_record(t, np.full(201, 0.5 / r), np.full(201, 0.5 / r)))
    assert np.allclose(odom.pose, [2.0, 2.0, 0.0]) and np.allclose(odom.twist, [0.5, 0.0])
    # Spin on the spot: the calibrated track turns the wheel speed difference into a smaller yaw rate.
    spin = WheelOdometry(JACKAL, 1.5, (0.0, 0.0, 0.0))
    wheel = 0.3 / r
    spin.update(_record(t, np.full(201, -wheel), np.full(201, wheel)))
    yaw_rate = 2 * 0.3 / (1.5 * JACKAL.track_width)
    assert np.isclose(spin.twist[1], yaw_rate) and np.isclose(np.unwrap([0.0, spin.pose[2]])[1], 2.0 * yaw_rate)
    # A constant-curvature arc lands on the circle it describes.
    arc = WheelOdometry(JACKAL, 1.0, (0.0, 0.0, 0.0))
    arc.update(_record(t, np.full(201, 0.4 / r), np.full(201, 0.6 / r)))
    v, w = 0.5, 0.2 / JACKAL.track_width
    expect = [v / w * np.sin(2 * w), v / w * (1 - np.cos(2 * w)), 2 * w]
    assert np.allclose(arc.pose, expect, atol=1e-5) and len(arc.trajectory) == 201


def test_odometry_velocity_is_a_rolling_mean_over_its_window():
    r = JACKAL.wheel_radius
    t = np.linspace(0.0, 1.0, 101)
    speed = np.where(t < 0.905, 0.0, 1.0 / r)  # the last 10 samples at 1 m/s: half of the 0.2 s window
    odom = WheelOdometry(JACKAL, 1.0, (0.0, 0.0, 0.0), velocity_window=0.2)
    odom.update(_record(t[:51], speed[:51], speed[:51]))
    odom.update(_record(t[50:], speed[50:], speed[50:]))
    assert odom.twist[0] == pytest.approx(0.5)


# --- move_base -----------------------------------------------------------------------------------


class _StubLocal:
    """A local planner that answers from a script: ``ok`` per call, never at the goal."""

    def __init__(self, oks: list[bool], costmap=None) -> None:
        self.oks = list(oks)
        self.plans = 0
        self.costmap = costmap

    def set_plan(self, plan) -> None:
        self.plans += 1

    def goal_reached(self, pose, vel) -> bool:
        return False

    def compute(self, pose, vel) -> LocalCommand:
        ok = self.oks.pop(0) if self.oks else False
        return LocalCommand(0.3 if ok else 0.0, 0.0, ok, "dwa", Choice(0.3, 0.0, 1.0 if ok else -1.0, pose[None], 1, 1))


class _FreeCostmap:
    def footprint_cost(self, poses, scale=1.0):
        return np.zeros(np.asarray(poses).shape[:-1])


def test_a_failing_local_planner_makes_move_base_replan_then_recover_then_abort():
    events = []
    local = _StubLocal([True, False], costmap=_FreeCostmap())
    nav = MoveBase(
        MoveBaseSettings(controller_patience=1.0), local, lambda pose: np.zeros((2, 2)), lambda t, e: events.append(e)
    )
    t, yaw, cycles = 0.0, 0.0, []
    while t < 60.0:
        cycle = nav.cycle(t, (0.0, 0.0, yaw), (0.0, cycles[-1].w if cycles else 0.0))
        cycles.append(cycle)
        if cycle.done:
            break
        yaw += cycle.w * 0.05  # the robot turns as told
        t += 0.05
    states = [c.state for c in cycles]
    assert states[0] == "planning" and states[1] == "controlling" and cycles[1].v == 0.3
    assert cycles[2].v == 0.0 and states[3] == "planning"  # a failure: zero, and plan again
    assert nav.recoveries_run == list(RECOVERY_BEHAVIORS)
    assert cycles[-1].done and cycles[-1].outcome == "aborted: no valid velocity after recoveries"
    assert any(c.state == "recovering" and c.w >= 0.4 for c in cycles)  # rotate_recovery turns on the spot
    assert local.plans == nav.plans > 2 and events[-1]["event"] == "aborted"


def test_a_goal_the_planner_cannot_reach_makes_move_base_give_up_after_its_patience():
    def no_plan(pose):
        raise PlanningError("no path")

    nav = MoveBase(MoveBaseSettings(planner_patience=0.5), _StubLocal([], costmap=_FreeCostmap()), no_plan)
    t, yaw, done = 0.0, 0.0, None
    while t < 60.0 and done is None:
        cycle = nav.cycle(t, (0.0, 0.0, yaw), (0.0, 0.0))
        done = cycle if cycle.done else None
        yaw, t = float(np.angle(np.exp(1j * (yaw + cycle.w * 0.05)))), t + 0.05
    assert done is not None and done.outcome == "aborted: no valid plan after recoveries"


def test_rotate_recovery_turns_a_full_circle_counter_clockwise_and_stops_where_it_began():
    rotation = RotateRecovery(MoveBaseSettings(), _FreeCostmap(), (0.0, 0.0, 0.5))
    yaw, turned = 0.5, 0.0
    for _ in range(400):
        w, finished = rotation.step((0.0, 0.0, np.arctan2(np.sin(yaw), np.cos(yaw))))
        if finished:
            break
        assert 0.4 <= w <= 1.0
        yaw += w * 0.05
        turned += w * 0.05
    assert finished and turned == pytest.approx(2 * np.pi, abs=0.15)
