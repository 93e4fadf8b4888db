"""Physics the simulator must show (issue 2), on short drives. Numbers in comments were measured."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mplog.bench.sim import heading_sweep
from mplog.errors import InputError
from mplog.robot import Robot
from mplog.sim.dart_robot import SkidSteerSim
from mplog.sim.faults import Faults
from mplog.timeseries import Commands
from mplog.world import World

JACKAL = Robot.load("jackal")


def drive(*segments, faults=(), world=None, start=(0.0, 0.0, 0.0), **kwargs):
    """A fresh simulator driven through (v, w, seconds) segments; returns it."""
    sim = SkidSteerSim(JACKAL, world, Faults.parse(list(faults)), start=start, **kwargs)
    for v, w, seconds in segments:
        sim.step(v, w, seconds)
    return sim


def peak_acceleration(faults=()):
    """Mean acceleration (m/s^2) from rest to 90% of a 1 m/s command, from a 2 ms record."""
    sim = drive((1.0, 0.0, 0.5), faults=faults, record_interval=0.002)
    rec = sim.record
    speed = np.diff(rec.poses[:, 0]) / np.diff(rec.t)
    return 0.9 / rec.t[1:][np.argmax(speed >= 0.9)]


def test_straight_drive_matches_commanded_speed():
    sim = drive((0.5, 0.0, 4.0))
    x, y, yaw = sim.pose
    assert sim.time == pytest.approx(4.0)
    # Measured 1.9764 m: the start from rest costs about 1% (the tyres slip a little while it accelerates).
    assert x == pytest.approx(0.5 * 4.0, rel=0.03)
    assert abs(y) < 1e-3 and abs(yaw) < 1e-3
    rec = sim.record
    assert np.allclose(rec.wheel_cmd[-1], 0.5 / JACKAL.wheel_radius)
    assert np.allclose(rec.wheel_actual[-1], 0.5 / JACKAL.wheel_radius, rtol=1e-3)


def test_in_place_turn_turns_less_than_the_unicycle():
    sim = drive((0.0, 1.0, 3.0))
    yaw = np.unwrap(sim.record.poses[:, 2])[-1]
    ratio = yaw / 3.0
    # A skid steer scrubs its wheels sideways: measured 0.667 of the ideal yaw with isotropic Coulomb tyres,
    # which is what the real Jackal's controller assumes (wheel separation multiplier 1.5, 1 / 1.5 = 0.667).
    # DART's own world-aligned friction pyramid gave 0.761 here, and anything from 0.60 to 0.98 by heading.
    assert 0.62 < ratio < 0.72
    x, y, _ = sim.pose
    assert np.hypot(x, y) < 0.01


def test_turning_on_the_spot_does_not_depend_on_the_heading():
    headings = (0.0, 15.0, 30.0, 37.0, 45.0, 60.0, 75.0, 90.0, 143.0)
    ratios = np.array(heading_sweep(JACKAL, headings))
    # Measured 0.6732 at every heading (spread below 1e-4); DART's friction pyramid gave 0.98 square to the
    # world axes and 0.60 at 45 degrees.
    assert (ratios.max() - ratios.min()) / ratios.mean() <= 0.02
    assert 0.62 < ratios.mean() < 0.72
    # From rest, too: the same turn started at 0 and at 37 degrees turns the same.
    turned = [np.unwrap(drive((0.0, 1.0, 1.5), start=(0.0, 0.0, h)).record.poses[:, 2]) for h in (0.0, 0.65)]
    assert turned[0][-1] - turned[0][0] == pytest.approx(turned[1][-1] - turned[1][0], rel=0.02)


def test_left_speed_cap_veers_left_and_right_cap_right():
    left = drive((0.8, 0.0, 3.0), faults=["left_speed_cap=5"])
    right = drive((0.8, 0.0, 3.0), faults=["right_speed_cap=5"])
    # Measured yaw +-1.62 rad after 3 s, mirror images of each other.
    assert left.pose[2] > 1.0 and left.pose[1] > 0.5
    assert right.pose[2] < -1.0 and right.pose[1] < -0.5
    assert left.pose[2] == pytest.approx(-right.pose[2], abs=1e-6)
    # The capped side turns at the cap while the controller, which knows no faults, asks for more.
    rec = left.record
    assert np.allclose(rec.wheel_actual[-1, [0, 2]], 5.0, atol=1e-6)
    assert np.allclose(rec.wheel_cmd[-1], 0.8 / JACKAL.wheel_radius)


def test_both_sides_capped_goes_straight_no_faster_than_the_cap():
    sim = drive((0.8, 0.0, 3.0), faults=["left_speed_cap=5", "right_speed_cap=5"])
    rec = sim.record
    assert abs(sim.pose[1]) < 1e-3 and abs(sim.pose[2]) < 1e-3
    speed = np.hypot(*np.diff(rec.poses[:, :2], axis=0).T) / np.diff(rec.t)
    cap_speed = 5.0 * JACKAL.wheel_radius
    assert speed.max() <= cap_speed * 1.005
    assert speed[-50:].mean() == pytest.approx(cap_speed, rel=0.01)
    assert rec.wheel_actual.max() <= 5.0 + 1e-6


def test_soft_left_tyres_curve_the_path_left():
    sim = drive((0.8, 0.0, 3.0), faults=["wheel_radius_scale_fl=0.9", "wheel_radius_scale_rl=0.9"])
    _, y, yaw = sim.pose
    # Measured yaw 0.41 rad and y 0.43 m after 2.2 m.
    assert yaw > 0.2 and y > 0.2
    soft_right = drive((0.8, 0.0, 3.0), faults=["wheel_radius_scale_fr=0.9", "wheel_radius_scale_rr=0.9"])
    assert soft_right.pose[2] < -0.2


def test_payload_slows_acceleration():
    healthy, loaded = peak_acceleration(), peak_acceleration(["payload_kg=10"])
    # Measured 5.4 and 3.8 m/s^2 (half torque 3.8): accelerating moves the load onto the rear wheels, whose
    # 5 N m motors then set the pace, the more so with the payload.
    assert loaded < 0.96 * healthy
    weak = peak_acceleration(["torque_scale=0.5"])
    assert weak < 0.8 * healthy


def test_no_hop_on_command_steps_with_payload():
    sim = drive(
        (1.5, 0.0, 1.0),
        (0.0, 0.0, 0.5),
        (-1.0, 0.0, 1.0),
        (0.0, 2.0, 1.0),
        (1.0, -1.5, 1.0),
        (0.0, 0.0, 0.5),
        faults=["payload_kg=10", "payload_offset=0 0 0.15"],
    )
    rec = sim.record
    roll_pitch = Rotation.from_matrix(rec.pose_se3[:, :3, :3]).as_euler("xyz")[:, :2]
    assert np.degrees(np.abs(roll_pitch).max()) < 2.0
    height = rec.pose_se3[:, 2, 3]
    assert height.max() - height.min() < 0.005


def test_same_inputs_give_identical_records():
    commands = Commands(np.array([0.0, 0.7, 1.3, 2.0]), np.array([0.6, 0.2, 0.0, 1.0]), np.array([0.0, 1.0, -2.0, 0.5]))
    records = []
    for _ in range(2):
        sim = SkidSteerSim(JACKAL, World.load("lab"), Faults.parse(["right_speed_cap=6", "payload_kg=5"]))
        records.append(sim.drive(commands, until=2.5))
    a, b = records
    for name in ("t", "pose_se3", "wheel_cmd", "wheel_actual", "collision"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_drive_is_a_zero_order_hold_of_the_commands():
    commands = Commands(np.array([0.0, 1.0]), np.array([0.5, 0.0]), np.array([0.3, -0.5]))
    sim = SkidSteerSim(JACKAL)
    rec = sim.drive(commands, until=2.0)
    stepped = drive((0.5, 0.3, 1.0), (0.0, -0.5, 1.0))
    assert np.array_equal(rec.pose_se3, stepped.record.pose_se3)
    assert rec.t[0] == 0.0 and rec.t[-1] == pytest.approx(2.0) and len(rec) == 201
    # A second call continues the clock; its record starts at the end of the first.
    more = sim.drive(commands, until=2.5)
    assert more.t[0] == pytest.approx(2.0) and more.t[-1] == pytest.approx(2.5)
    assert len(sim.record) == 251


def test_chassis_collision_with_an_obstacle_is_recorded():
    lab = World.load("lab")
    # The 0.6 m deep box centred at (4.3, 0): its face is at x = 4.0.
    sim = drive((0.8, 0.0, 6.0), world=lab)
    rec = sim.record
    assert rec.collided
    first = rec.t[rec.collision][0]
    assert rec.poses[rec.t == first][0, 0] + 0.5 * JACKAL.length == pytest.approx(4.0, abs=0.03)
    assert sim.pose[0] + 0.5 * JACKAL.length < 4.05  # stopped by the box, not through it
    free = drive((0.8, 0.0, 2.0), world=lab)
    assert not free.record.collided


def test_start_pose_reset_and_record_rate():
    sim = drive((0.5, 0.0, 1.0), start=(1.0, -2.0, np.pi / 2), record_interval=0.02)
    x, y, yaw = sim.pose
    assert x == pytest.approx(1.0, abs=0.01) and y > -2.0 + 0.4 and yaw == pytest.approx(np.pi / 2, abs=1e-3)
    assert np.allclose(np.diff(sim.record.t), 0.02)
    assert sim.record.poses[0] == pytest.approx([1.0, -2.0, np.pi / 2], abs=1e-4)
    sim.reset((0.0, 0.0, 0.0))
    assert sim.time == 0.0 and len(sim.record) == 1
    assert sim.pose == pytest.approx((0.0, 0.0, 0.0), abs=1e-4)
    assert sim.pose_se3[2, 3] == pytest.approx(JACKAL.chassis_height, abs=1e-3)


def test_bad_arguments_are_input_errors():
    sim = SkidSteerSim(JACKAL)
    with pytest.raises(InputError, match="positive duration"):
        sim.step(0.5, 0.0, -1.0)
    with pytest.raises(InputError, match="not finite"):
        sim.step(float("nan"), 0.0, 1.0)
    with pytest.raises(InputError, match="later end time"):
        sim.drive(Commands(np.array([0.0]), np.array([0.1]), np.array([0.0])), until=0.0)
    with pytest.raises(InputError, match="multiple"):
        SkidSteerSim(JACKAL, record_interval=0.003)
    with pytest.raises(InputError, match="time step"):
        SkidSteerSim(JACKAL, time_step=0.5)
    with pytest.raises(InputError, match="start pose"):
        SkidSteerSim(JACKAL, start=(0.0, 1.0))
    with pytest.raises(InputError, match="inside an obstacle"):
        SkidSteerSim(JACKAL, World.load("lab"), start=(4.3, 0.5, 0.0))
