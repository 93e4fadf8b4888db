"""Motion on slopes: primitives carry their pitch, clustering keeps ramps apart, the report leaves slopes out."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mplog.geometry import wrap_angle
from mplog.odometry.trajectory import pitch_of, with_attitude
from mplog.primitives.extract import extract_primitives
from mplog.primitives.features import FeatureScales, feature_matrix
from mplog.primitives.primitive import MotionPrimitive
from mplog.report.degradation import DegradationConfig, estimate_degradation
from mplog.report.verdict import judge
from mplog.robot import Robot
from mplog.timeseries import Commands, Trajectory
from mplog.world import World

ROBOT = Robot.load("jackal")


def straight(pitch: float = 0.0) -> MotionPrimitive:
    k = np.arange(1, 6)
    return MotionPrimitive(
        commands=np.tile([0.5, 0.0], (5, 1)), dt=np.full(5, 0.2), path=np.c_[0.1 * k, 0 * k, 0 * k], pitch=pitch
    )


def test_primitives_carry_their_pitch_and_older_files_read_as_level():
    mp = straight(-0.17)
    assert MotionPrimitive.from_dict(mp.to_dict()).pitch == -0.17
    old = mp.to_dict()
    del old["pitch"]
    assert MotionPrimitive.from_dict(old).pitch == 0.0
    # Cut from a log: the time average of the base's pitch over the window.
    t = np.arange(0.0, 3.0, 0.1)
    trajectory = Trajectory(t, np.c_[0.5 * t, 0 * t, 0 * t])
    commands = Commands(np.arange(0.0, 3.0, 0.05), np.full(60, 0.5), np.zeros(60))
    prims, _ = extract_primitives(trajectory, commands, pitch=np.where(t < 1.05, 0.0, -0.2))
    assert prims[0].pitch == 0.0 and -0.2 < prims[1].pitch < -0.18
    assert [p.pitch for p in extract_primitives(trajectory, commands)[0]] == [0.0, 0.0]


def test_a_ramp_primitive_sits_apart_from_its_level_twin_and_level_distances_stay():
    scales = FeatureScales()
    level, ramp = feature_matrix([straight(), straight(math.radians(-10.0))], scales)
    assert np.linalg.norm(level - ramp) == pytest.approx(math.radians(10.0) / scales.pitch)
    assert np.linalg.norm(level - ramp) > 3.0
    # Between level MPs the pitch adds nothing.
    a, b = feature_matrix(
        [straight(), MotionPrimitive(np.tile([0.3, 0.2], (5, 1)), np.full(5, 0.2), np.ones((5, 3)))], scales
    )
    assert a[-1] == b[-1] == 0.0


def test_attitude_of_the_base_is_written_beside_the_smoothed_planar_pose():
    from mplog.geometry import se3_from_xyz_rpy

    base = np.stack([se3_from_xyz_rpy([1.0, 2.0, 0.3], [0.02, -0.17, 0.5])])
    smoothed = Trajectory(np.zeros(1), np.array([[1.01, 2.0, 0.51]]))
    pose = with_attitude(smoothed, base)
    assert pitch_of(pose)[0] == pytest.approx(-0.17) and pose[0, 2, 3] == 0.3
    assert np.arctan2(pose[0, 1, 0], pose[0, 0, 0]) == pytest.approx(0.51) and pose[0, 0, 3] == 1.01


def _drive_over_a_hill(slope_deg: float):
    """The simulated healthy robot driving back and forth along a long ridge (inclines of 5 m) at three speeds,
    steering along its axis: its record's planar trajectory and pitch, and the commands."""
    from mplog.sim.dart_robot import SkidSteerSim

    hill = {"center": [0.0, 0.0], "length": 5.0, "width": 4.0, "slope_deg": slope_deg}
    world = World.from_dict({"name": "hill", "bounds": [-12, 12, -4, 4], "ramp": [hill]})
    sim = SkidSteerSim(ROBOT, world, start=(-6.5, 0.0, 0.0))
    t, v, w = [], [], []

    def send(speed: float, turn: float) -> None:
        t.append(sim.time)
        v.append(speed)
        w.append(turn)
        sim.step(speed, turn, 0.05)

    goal = 0.0
    for speed in (0.5, 0.8, 1.1):
        while (sim.pose[0] < 6.5) if goal == 0.0 else (sim.pose[0] > -6.5):
            _, y, yaw = sim.pose
            off = y if goal == 0.0 else -y
            send(speed, float(np.clip(-1.5 * wrap_angle(yaw - goal) - off, -0.6, 0.6)))
        goal = math.pi if goal == 0.0 else 0.0
        while abs(wrap_angle(sim.pose[2] - goal)) > 0.05:
            send(0.0, 1.0)
    record = sim.record
    return record.to_trajectory(), pitch_of(record.pose_se3), Commands(np.array(t), np.array(v), np.array(w))


@pytest.mark.slow
def test_a_robot_slowed_by_a_slope_is_not_reported_as_degraded():
    trajectory, pitch, commands = _drive_over_a_hill(20.0)
    assert np.mean(np.abs(pitch) > math.radians(2.0)) > 0.5, "most of the drive is on the inclines"
    config = DegradationConfig(bootstrap=10)
    blind, _ = estimate_degradation(trajectory, commands, ROBOT, config)
    aware, _ = estimate_degradation(trajectory, commands, ROBOT, config, pitch=pitch)
    # Seen in the plane, the climbs are shorter by the incline's cosine: as if the robot were slow.
    assert blind.speed_gain.value < 0.96
    assert any(f.kind == "speed_gain" for f in judge(blind, ROBOT).findings)
    assert aware.speed_gain.value == pytest.approx(1.0, abs=0.02)
    assert aware.sloped_seconds > 20.0 and aware.moving_seconds > 10.0
    verdict = judge(aware, ROBOT)
    assert not verdict.degraded, verdict.sentence
