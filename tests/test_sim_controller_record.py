import numpy as np
import pytest

from mplog.errors import InputError
from mplog.geometry import se2_to_se3, se3_interpolate, se3_to_se2
from mplog.robot import Robot
from mplog.sim.controller import TwistController
from mplog.sim.record import SimRecord

JACKAL = Robot.load("jackal")


def test_controller_ramps_at_the_acceleration_limits_and_clamps_speed():
    ctl = TwistController(JACKAL)
    dt = 0.002
    twists = ctl.ramp(np.tile([5.0, -10.0], (500, 1)), dt)
    # Linear speed rises by max_linear_accel * dt per period until it reaches the speed limit.
    assert np.allclose(np.diff(twists[:20, 0]), JACKAL.max_linear_accel * dt)
    assert twists[-1, 0] == pytest.approx(JACKAL.max_linear_speed)
    assert twists[-1, 1] == pytest.approx(-JACKAL.max_angular_speed)
    assert np.all(np.abs(np.diff(twists[:, 1])) <= JACKAL.max_angular_accel * dt + 1e-12)
    # The ramp keeps its state across calls, and reset clears it.
    assert ctl.twist == tuple(twists[-1])
    ctl.reset()
    assert ctl.twist == (0.0, 0.0)


def test_controller_uses_nominal_kinematics_for_all_four_wheels():
    ctl = TwistController(JACKAL)
    wheels = ctl.wheel_commands(np.tile([0.4, 1.0], (200, 1)), 0.01)
    left, right = JACKAL.twist_to_wheel_speeds(0.4, 1.0)
    assert np.allclose(wheels[-1], [left, right, left, right])


def _record(n=5):
    t = np.arange(n) * 0.1
    poses = np.stack([t, 0.5 * t, np.linspace(0.0, 3.0, n)], axis=-1)
    wheels = np.tile(np.arange(4.0), (n, 1)) * t[:, None]
    return SimRecord(t, se2_to_se3(poses, z=0.18), wheels, wheels, np.array([False, True] + [False] * (n - 2)))


def test_record_views_and_interpolation():
    rec = _record()
    assert len(rec) == 5 and rec.collided
    assert np.allclose(rec.poses[:, 2], np.linspace(0.0, 3.0, 5))
    traj = rec.to_trajectory()
    assert np.array_equal(traj.t, rec.t) and np.array_equal(traj.poses, rec.poses)
    mid = rec.pose_se3_at(0.05)
    assert se3_to_se2(mid) == pytest.approx([0.05, 0.025, 0.375])
    assert mid[2, 3] == pytest.approx(0.18)
    many = rec.pose_se3_at(np.array([[-1.0, 0.4], [0.1, 9.0]]))
    assert many.shape == (2, 2, 4, 4)
    assert np.allclose(many[0, 0], rec.pose_se3[0]) and np.allclose(many[1, 1], rec.pose_se3[-1])
    assert rec.wheel_actual_at(0.25) == pytest.approx([0.0, 0.25, 0.5, 0.75])
    part = rec.slice(0.1, 0.35)
    assert np.allclose(part.t, [0.1, 0.2, 0.3]) and part.collided


def test_interpolation_takes_the_short_way_round():
    times = np.array([0.0, 1.0])
    ends = se2_to_se3(np.array([[0.0, 0.0, 3.0], [0.0, 0.0, -3.0]]))
    yaw = se3_to_se2(se3_interpolate(times, ends, 0.5))[2]
    assert abs(yaw) == pytest.approx(np.pi, abs=1e-9)


def test_record_shapes_are_checked():
    rec = _record()
    with pytest.raises(InputError, match="wheel_cmd has shape"):
        SimRecord(rec.t, rec.pose_se3, rec.wheel_cmd[:, :2], rec.wheel_actual, rec.collision)


def test_interpolation_of_a_single_sample_holds_it():
    one = se2_to_se3(np.array([[1.0, 2.0, 0.5]]))
    out = se3_interpolate([0.0], one, [-1.0, 0.0, 2.0])
    assert out.shape == (3, 4, 4) and np.allclose(out, one[0])
