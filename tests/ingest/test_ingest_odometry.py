"""Lidar odometry (KISS-ICP wrapper and its guards), the extrinsic, the floor, and the accuracy measure."""

from __future__ import annotations

import numpy as np
import pytest
from bagtools import arc, lab_scan
from scipy.spatial.transform import Rotation

from mplog.geometry import se2_relative, se3_from_xyz_rpy, se3_to_se2, wrap_angle
from mplog.io.pointcloud import Scan
from mplog.odometry.accuracy import align_se2, trajectory_error
from mplog.odometry.extrinsic import static_extrinsic
from mplog.odometry.ground import GroundMap, estimate_ground
from mplog.odometry.lidar import LidarOdometry, OdometryConfig, normalised_times
from mplog.odometry.trajectory import pitch_of, sensor_to_base, smooth
from mplog.timeseries import Trajectory

B = se3_from_xyz_rpy([0.0, 0.0, 0.4], [0.0, 0.0, 0.0])


def _scans(pose_at, n: int, columns: int = 360, equal_times: bool = False) -> list[Scan]:
    scans = []
    for k in range(n):
        xyz, times = lab_scan(pose_at, 0.1 * k, columns)
        if equal_times:
            times = np.zeros_like(times)
        scans.append(Scan(0.1 * k, 0.1 * k, xyz, times, "velodyne"))
    return scans


def test_normalised_times_are_kiss_icps_zero_to_one_or_a_reason():
    base = Scan(0.0, 0.0, np.zeros((3, 3)), np.array([0.0, 0.05, 0.1]), "v")
    times, reason = normalised_times(base, deskew=True)
    assert reason == "" and np.allclose(times, [0.0, 0.5, 1.0])
    assert normalised_times(Scan(0.0, 0.0, np.zeros((3, 3)), np.zeros(3), "v"), True) == (None, "equal_times")
    assert normalised_times(Scan(0.0, 0.0, np.zeros((3, 3)), None, "v"), True) == (None, "no_time_field")
    assert normalised_times(Scan(0.0, 0.0, np.zeros((2, 3)), np.array([0.0, 5.0]), "v"), True)[1] == "implausible_times"


def test_scans_whose_points_share_one_time_register_without_deskewing():
    # With deskew on, such a scan would make KISS-ICP abort the whole process (DESIGN.md); here it registers.
    odometry = LidarOdometry()
    ground = estimate_ground(_scans(arc(0.0), 1)[0].points, np.eye(4) @ B)
    results = [odometry.register(s, ground) for s in _scans(arc(0.3, 0.0, (-1.0, 0.0, 0.0)), 12, equal_times=True)]
    assert all(r is not None and not r.deskewed for r in results)
    assert odometry.stats.equal_times == 12 and odometry.stats.deskewed == 0
    assert results[-1].pose[0, 3] == pytest.approx(0.3 * 1.1, abs=0.05)


def test_odometry_follows_a_distorted_arc_with_deskewing():
    pose_at = arc(0.5, 0.3, (-1.0, -1.0, 0.2))
    scans = _scans(pose_at, 25)
    odometry = LidarOdometry()
    ground = estimate_ground(scans[0].points, np.eye(4))
    poses = [odometry.register(s, ground) for s in scans]
    assert all(p is not None and p.deskewed for p in poses)
    # The pose refers to the end of each sweep; compare the motion between the first and last of them.
    est = se2_relative(se3_to_se2(poses[0].pose), se3_to_se2(poses[-1].pose))
    truth = se2_relative(pose_at(poses[0].t), pose_at(poses[-1].t))
    assert np.hypot(*(est[:2] - truth[:2])) < 0.04
    assert abs(est[2] - truth[2]) < np.radians(1.0)


def test_ground_filter_removes_the_standing_still_bias_of_floor_rings():
    # Driving straight down the lab: with the floor's rings in, KISS-ICP under-reports the distance.
    pose_at = arc(0.3, 0.0, (-2.0, 1.0, 0.0))
    scans = _scans(pose_at, 40)
    ground = estimate_ground(scans[0].points, np.eye(4))
    travelled = 0.3 * 3.9
    kept, filtered = LidarOdometry(), LidarOdometry()
    for s in scans:
        a, b = kept.register(s), filtered.register(s, ground)
    assert abs(b.pose[0, 3] - travelled) < 0.03
    assert a.pose[0, 3] < travelled - 0.1  # measured: 0.94 m of 1.17 m


def _ground_seen(base: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Returns (base_link) of a floor with a 10-degree ramp rising along +x from x = 1 and a wall at y = 6, seen
    from ``base``: rays fanned out around the base, cast onto the height field."""
    r, a = np.sqrt(rng.uniform(1.2**2, 12.0**2, 30000)), rng.uniform(-np.pi, np.pi, 30000)
    x, y = base[0, 3] + r * np.cos(a), base[1, 3] + r * np.sin(a)
    z = np.clip((x - 1.0) * np.tan(np.radians(10.0)), 0.0, None) + rng.normal(0.0, 0.01, x.size)
    wall = np.c_[rng.uniform(-5, 5, 3000), np.full(3000, 6.0), rng.uniform(0.0, 1.5, 3000)]
    world = np.r_[np.c_[x, y, z], wall]
    return (world - base[:3, 3]) @ base[:3, :3]  # world -> base_link


def test_ground_map_puts_a_drifted_base_back_on_the_ramp_it_mapped_from_the_floor():
    rng = np.random.default_rng(0)
    ground = GroundMap(top=0.584)
    floor = se3_from_xyz_rpy([-2.0, 0.0, 0.0], [0.0, 0.0, 0.3])
    assert ground.fit(floor, _ground_seen(floor, rng)) is None  # nothing mapped yet
    ground.add(floor, _ground_seen(floor, rng))  # the ramp ahead, seen from the floor
    on_ramp = se3_from_xyz_rpy([2.5, 0.5, 1.5 * np.tan(np.radians(10.0))], [0.0, -np.radians(10.0), 0.0])
    drifted = se3_from_xyz_rpy([2.5, 0.5, 0.1], [np.radians(1.5), -np.radians(7.0), 0.02])
    fixed = ground.fit(drifted, _ground_seen(on_ramp, rng))
    assert fixed is not None
    angles = Rotation.from_matrix(fixed[:3, :3]).as_euler("ZYX", degrees=True)
    assert abs(angles[1] + 10.0) < 0.2 and abs(angles[2]) < 0.2, "the ramp's pitch, no roll (1.5 degrees off before)"
    assert angles[0] == pytest.approx(np.degrees(0.02)), "heading kept"
    assert np.allclose(fixed[:2, 3], drifted[:2, 3]) and abs(fixed[2, 3] - on_ramp[2, 3]) < 0.01
    # The wall is no ground: a map of it alone gives nothing to fit to.
    walls = GroundMap(top=0.584)
    walls.add(floor, _ground_seen(floor, rng)[-3000:])
    assert walls.fit(floor, _ground_seen(floor, rng)) is None


def test_odometry_up_a_ramp_follows_its_pitch_and_keeps_x_y():
    """The simulated robot drives over the yard's 10-degree ramp; scans from the simulated VLP-16 (1-degree
    columns). Pressing the base flat would tilt every scan by the slope against the map."""
    from mplog.robot import Robot
    from mplog.sim.dart_robot import SkidSteerSim
    from mplog.sim.lidar import Vlp16
    from mplog.world import World

    world, robot = World.load("yard"), Robot.load("jackal")
    sim = SkidSteerSim(robot, world, start=(-1.0, 0.0, 0.0))
    record = sim.step(0.5, 0.05, 10.0)
    lidar, mount = Vlp16(azimuth_step_deg=1.0), robot.lidar_extrinsic
    rng = np.random.default_rng(0)
    odometry = LidarOdometry(OdometryConfig(threads=1))
    ground = None
    times, poses = [], []
    for k in range(int(record.t[-1] / lidar.period)):
        points = lidar.scan(world, lambda t: record.pose_se3_at(t) @ mount, k * lidar.period, rng)
        xyz = np.c_[points["x"], points["y"], points["z"]].astype(float)
        scan = Scan(k * lidar.period, k * lidar.period, xyz, points["time"].astype(float), "velodyne")
        ground = ground or estimate_ground(xyz, mount)
        registered = odometry.register(scan, ground)
        times.append(registered.t)
        poses.append(registered.pose)
    base = sensor_to_base(np.stack(poses), mount)
    truth = np.linalg.inv(record.pose_se3_at(times[0])) @ record.pose_se3_at(np.array(times))
    climbing = pitch_of(truth) < -np.radians(9.5)  # on the incline, past its foot
    assert climbing.sum() > 20 and odometry.stats.ground_followed == len(times) - 1  # all but the first
    error = np.abs(np.degrees(pitch_of(base) - pitch_of(truth)))
    # Larger where the pitch changes within a sweep: at the foot and the top.
    assert np.median(error[climbing]) < 0.2 and np.percentile(error[climbing], 90) < 0.5 and error.max() < 2.0
    height_error = np.abs(base[:, 2, 3] - truth[:, 2, 3])
    assert np.median(height_error) < 0.03 and height_error.max() < 0.1
    xy_error = np.hypot(*(base[:, :2, 3] - truth[:, :2, 3]).T)  # raw poses of sparse (1-degree) scans
    assert np.sqrt(np.mean(xy_error**2)) < 0.03 and xy_error.max() < 0.1


def test_smoothing_removes_jitter_keeps_constant_acceleration_and_respects_gaps():
    t = np.r_[np.arange(0.0, 5.0, 0.1), np.arange(8.0, 10.0, 0.1)]  # a 3 s gap
    exact = np.c_[0.2 * t**2, 1.0 - 0.5 * t, np.sin(0.3 * t)]
    assert np.allclose(smooth(Trajectory(t, exact), 1.1).poses[:, :2], exact[:, :2])  # quadratics stay
    noisy = exact + np.c_[np.random.default_rng(2).normal(0.0, 0.01, (t.size, 2)), np.zeros(t.size)]
    smoothed = smooth(Trajectory(t, noisy), 1.1).poses
    assert np.std(smoothed[:, :2] - exact[:, :2]) < 0.6 * np.std(noisy[:, :2] - exact[:, :2])
    yaw = np.c_[np.zeros((t.size, 2)), np.pi - 0.01 + 0.2 * t]  # wraps through +-pi
    assert np.allclose(wrap_angle(smooth(Trajectory(t, yaw), 1.1).poses[:, 2] - yaw[:, 2]), 0.0, atol=1e-9)
    assert smooth(Trajectory(t, noisy), 0.0) is not None and np.array_equal(
        smooth(Trajectory(t, noisy), 0.0).poses, noisy
    )


def test_too_few_points_are_skipped_and_counted():
    odometry = LidarOdometry()
    assert odometry.register(Scan(0.0, 0.0, np.ones((20, 3)), None, "v")) is None
    assert odometry.stats.too_few_points == 1 and odometry.stats.scans == 0


def test_real_static_vlp16_moves_less_than_5_cm(realdata):
    from mplog.extraction import extract

    result = extract(realdata / "nebula_vlp16")
    xy = result.trajectory.poses[:, :2]
    assert len(result.trajectory) == 4
    assert np.hypot(*(xy - xy[0]).T).max() < 0.05


def test_real_luminar_vehicle_moves_several_metres(realdata):
    from mplog.extraction import extract

    result = extract(realdata / "embag_luminar" / "test.bag")
    assert len(result.trajectory) == 5
    assert 5.0 < result.trajectory.path_length() < 15.0  # SOURCES.md: about 9 m in 0.4 s


def test_static_extrinsic_follows_a_chain_of_frames():
    plate = se3_from_xyz_rpy([0.1, 0.0, 0.2], [0.0, 0.0, 0.5])
    lidar = se3_from_xyz_rpy([0.0, 0.05, 0.15], [0.0, 0.1, 0.0])
    transforms = [("base_link", "top_plate", plate), ("top_plate", "velodyne", lidar), ("base_link", "imu", np.eye(4))]
    assert np.allclose(static_extrinsic(transforms, "base_link", "velodyne"), plate @ lidar)
    assert np.allclose(static_extrinsic(transforms, "imu", "velodyne"), plate @ lidar)
    assert np.allclose(static_extrinsic(transforms, "velodyne", "base_link"), np.linalg.inv(plate @ lidar))
    assert static_extrinsic(transforms, "base_link", "camera") is None


def test_floor_is_found_below_base_link():
    xyz, _ = lab_scan(arc(0.0, 0.0, (0.5, 0.5, 0.0)), 0.0)  # sensor 0.4 m above the floor
    mount = se3_from_xyz_rpy([0.0, 0.0, 0.25], [0.0, 0.0, 0.0])  # base_link 0.15 m above the floor
    ground = estimate_ground(xyz, mount)
    assert ground.floor_z == pytest.approx(-0.15, abs=0.01)
    assert np.percentile(ground.in_base(xyz)[:, 2] - ground.floor_z, 1) == pytest.approx(0.0, abs=0.02)


def test_alignment_recovers_a_planar_transform_and_errors_are_measured():
    rng = np.random.default_rng(4)
    t = np.linspace(0.0, 10.0, 101)
    truth = Trajectory(t, np.c_[np.cos(t), np.sin(2 * t), 0.3 * t])
    c, s = np.cos(0.7), np.sin(0.7)
    moved = (truth.poses[:, :2] - [1.0, 2.0]) @ np.array([[c, -s], [s, c]])
    estimate = Trajectory(t, np.c_[moved, truth.poses[:, 2] - 0.7])
    _, shift, angle = align_se2(estimate.poses[:, :2], truth.poses[:, :2])
    assert angle == pytest.approx(0.7) and np.allclose(shift, [1.0, 2.0])
    assert trajectory_error(estimate, truth).ate_rmse < 1e-9
    noisy = Trajectory(t, estimate.poses + np.c_[rng.normal(0, 0.01, (101, 2)), np.zeros(101)])
    err = trajectory_error(noisy, truth)
    assert 0.007 < err.ate_rmse < 0.02 and err.yaw_rmse < 3e-3


def test_turning_on_the_spot_aligns_by_heading():
    t = np.linspace(0.0, 5.0, 51)
    truth = Trajectory(t, np.c_[np.full(51, 2.0), np.full(51, 1.0), 0.8 * t])
    estimate = Trajectory(t, np.c_[np.zeros(51), np.zeros(51), 0.8 * t - 1.0 + np.radians(0.5)])
    err = trajectory_error(estimate, truth)
    assert err.ate_rmse < 1e-9 and err.yaw_rmse < 1e-9
