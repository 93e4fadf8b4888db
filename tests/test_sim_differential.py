"""A differential drive on casters simulates as itself: it turns on the spot at the commanded rate (no wheel scrub,
unlike a skid steer), drives straight at the commanded speed and keeps to its caps."""

import numpy as np
import pytest

from mplog.errors import InputError
from mplog.robot import Robot
from mplog.sim.dart_robot import SkidSteerSim
from mplog.sim.faults import Faults


def _rates(robot: str, v: float, w: float, seconds: float = 3.0, faults: Faults | None = None):
    """Forward speed and yaw rate after the first second of holding (v, w), the end pose, and the record."""
    sim = SkidSteerSim(Robot.load(robot), faults=faults)
    rec = sim.step(v, w, seconds)
    late = rec.t > 1.0
    t, poses = rec.t[late], rec.poses[late]
    yaw = np.unwrap(poses[:, 2])
    heading = 0.5 * (yaw[0] + yaw[-1])
    forward = (poses[-1, 0] - poses[0, 0]) * np.cos(heading) + (poses[-1, 1] - poses[0, 1]) * np.sin(heading)
    return forward / (t[-1] - t[0]), (yaw[-1] - yaw[0]) / (t[-1] - t[0]), rec.poses[-1], rec


@pytest.mark.parametrize("robot", ["neato", "turtlebot3_burger", "turtlebot3_waffle"])
def test_it_spins_on_the_spot_at_the_commanded_rate(robot):
    v, w, end, _ = _rates(robot, 0.0, 1.0)
    assert w == pytest.approx(1.0, rel=0.01)
    assert abs(v) < 1e-3 and np.hypot(end[0], end[1]) < 0.005, "a differential drive turns about its axle's centre"


@pytest.mark.parametrize("robot", ["neato", "turtlebot3_burger"])
def test_it_drives_straight_at_the_commanded_speed_both_ways(robot):
    for command in (0.15, -0.15):
        v, w, end, rec = _rates(robot, command, 0.0)
        assert v == pytest.approx(command, rel=0.01)
        assert abs(w) < 1e-3 and abs(end[1]) < 1e-3
    standing = rec.pose_se3[-1]
    assert standing[2, 3] == pytest.approx(Robot.load(robot).chassis_height, abs=1e-3), "on its wheels and casters"
    assert abs(standing[2, 0]) < 1e-3, "level: neither nose nor tail down"


def test_it_keeps_to_its_top_speed_and_turn_rate():
    neato = Robot.load("neato")
    v, _, _, _ = _rates("neato", 1.0, 0.0)
    assert v == pytest.approx(neato.max_linear_speed, rel=0.01)
    _, w, _, _ = _rates("neato", 0.0, 5.0)
    assert w == pytest.approx(neato.max_angular_speed, rel=0.01)


def test_its_faults_are_those_of_its_two_wheels():
    _, w, _, _ = _rates("neato", 0.15, 0.0, faults=Faults(wheel_radius_scale_fl=0.9))
    # The left rim runs at 0.9 of the right's: 0.015 m/s less over the 0.248 m track turns it left.
    assert w == pytest.approx(0.1 * 0.15 / 0.248 / 0.95, rel=0.1)
    _, w, _, _ = _rates("neato", 0.15, 0.0, faults=Faults(left_speed_cap=2.0))
    # The left rim held to 2 rad/s (0.07 m/s) against the right's 0.15 m/s.
    assert w == pytest.approx((0.15 - 2.0 * 0.035) / 0.248, rel=0.05)
    with pytest.raises(InputError, match="one wheel a side: it has no rl wheel"):
        SkidSteerSim(Robot.load("neato"), faults=Faults(wheel_radius_scale_rl=0.9))
