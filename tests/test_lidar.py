import numpy as np
import pytest

from mplog.errors import ConfigError
from mplog.geometry import se2_to_se3, se3_interpolate
from mplog.sim.lidar import LASER_ELEVATIONS_DEG, POINT_DTYPE, RING_OF_LASER, Vlp16
from mplog.world import World

HALF_X, HALF_Y, WALL = 2.0, 3.0, 2.0
SENSOR_Z = 0.584


def box_room() -> World:
    return World.from_dict({"name": "room", "room": {"size": [2 * HALF_X, 2 * HALF_Y], "wall_height": WALL}})


def held(pose: np.ndarray):
    return lambda t: np.broadcast_to(pose, (len(t), 4, 4))


def turning(omega: float, xy=(0.3, -0.2)):
    """Sensor poses of a robot turning in place at omega rad/s, sampled like a simulator record."""
    t = np.linspace(0.0, 1.0, 501)
    poses = se2_to_se3(np.stack([np.full_like(t, xy[0]), np.full_like(t, xy[1]), omega * t], -1), z=SENSOR_Z)
    return lambda tq: se3_interpolate(t, poses, tq)


def analytic_range(origin: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Distance to the floor or the walls of the room along each direction, worked out plane by plane."""
    best = np.full(len(directions), np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for axis, half in ((0, HALF_X), (1, HALF_Y)):
            for sign in (1.0, -1.0):
                t = (sign * half - origin[axis]) / directions[:, axis]
                z = origin[2] + t * directions[:, 2]
                best = np.where((t > 0) & (z >= 0) & (z <= WALL) & (t < best), t, best)
        t = -origin[2] / directions[:, 2]
        best = np.where((t > 0) & (t < best), t, best)
    return best


def world_points(points: np.ndarray, pose_at, t_start: float = 0.0) -> np.ndarray:
    xyz = np.stack([points["x"], points["y"], points["z"]], -1).astype(float)
    poses = pose_at(t_start + points["time"].astype(float))
    return np.einsum("nij,nj->ni", poses[:, :3, :3], xyz) + poses[:, :3, 3]


def distance_to_room(p: np.ndarray) -> np.ndarray:
    return np.min(np.abs(np.stack([HALF_X - np.abs(p[:, 0]), HALF_Y - np.abs(p[:, 1]), p[:, 2]], -1)), axis=1)


def test_layout_matches_the_velodyne_driver():
    assert POINT_DTYPE.itemsize == 22 and POINT_DTYPE.names == ("x", "y", "z", "intensity", "ring", "time")
    assert POINT_DTYPE.fields["ring"][1] == 16 and POINT_DTYPE.fields["time"][1] == 18
    assert list(RING_OF_LASER[:4]) == [0, 8, 1, 9]
    assert np.all(np.diff(LASER_ELEVATIONS_DEG[np.argsort(RING_OF_LASER)]) == 2.0)
    lidar = Vlp16()
    assert lidar.columns == 1800
    times = lidar.firing_times()
    assert times.shape == (1800, 16) and times[0, 0] == 0.0 and times[-1, -1] < lidar.period
    assert np.all(np.diff(times.reshape(-1)) > 0), "lasers fire one after another"


def test_ranges_match_analytic_distances_in_a_box_room_within_the_noise():
    lidar = Vlp16(azimuth_step_deg=1.0)
    pose = se2_to_se3(np.array([0.3, -0.2, 0.4]), z=SENSOR_Z)
    points = lidar.scan(box_room(), held(pose), 0.0, np.random.default_rng(0))
    assert len(points) == 16 * 360, "every ray hits the floor or a wall"
    xyz = np.stack([points["x"], points["y"], points["z"]], -1).astype(float)
    ranges = np.linalg.norm(xyz, axis=1)
    directions = (pose[:3, :3] @ (xyz / ranges[:, None]).T).T
    residual = ranges - analytic_range(pose[:3, 3], directions)
    assert abs(residual.mean()) < 0.002
    assert residual.std() == pytest.approx(lidar.range_noise, rel=0.1)
    assert np.max(np.abs(residual)) < 5 * lidar.range_noise
    # Each ring sits at its laser's elevation.
    elevation = np.rad2deg(np.arcsin(xyz[:, 2] / ranges))
    expected = np.sort(LASER_ELEVATIONS_DEG)[points["ring"]]
    assert np.max(np.abs(elevation - expected)) < 0.5


def test_noise_is_seeded_and_off_when_zero():
    room, pose = box_room(), held(se2_to_se3(np.array([0.0, 0.0, 0.0]), z=SENSOR_Z))
    lidar = Vlp16(azimuth_step_deg=2.0)
    a = lidar.scan(room, pose, 0.0, np.random.default_rng(3))
    b = lidar.scan(room, pose, 0.0, np.random.default_rng(3))
    c = lidar.scan(room, pose, 0.0, np.random.default_rng(4))
    assert a.tobytes() == b.tobytes() and a.tobytes() != c.tobytes()
    exact = Vlp16(azimuth_step_deg=2.0, range_noise=0.0).scan(room, pose, 0.0, np.random.default_rng(0))
    assert np.max(distance_to_room(world_points(exact, pose))) < 1e-5


def test_intensity_is_darker_on_the_floor_and_at_grazing_incidence():
    pose = held(se2_to_se3(np.array([0.0, 0.0, 0.0]), z=SENSOR_Z))
    points = Vlp16(azimuth_step_deg=1.0, range_noise=0.0).scan(box_room(), pose, 0.0, np.random.default_rng(0))
    floor = world_points(points, pose)[:, 2] < 0.01
    assert 0 < points["intensity"][floor].mean() < points["intensity"][~floor].mean() <= 100
    # Along the +x wall (2 m away) straight ahead is brighter than the oblique far end of the same ring.
    ring = points["ring"] == 8
    x, y = points["x"][ring], points["y"][ring]
    on_wall = x > 1.95
    ahead = on_wall & (np.abs(y) < 0.2)
    oblique = on_wall & (np.abs(y) > 2.0)
    assert points["intensity"][ring][ahead].min() > points["intensity"][ring][oblique].max()


def test_a_scan_taken_while_turning_is_motion_distorted():
    lidar = Vlp16(azimuth_step_deg=0.5, range_noise=0.0)
    omega = 1.5
    moving = turning(omega)
    points = lidar.scan(box_room(), moving, 0.2, np.random.default_rng(0))
    late = points["time"] > 0.08
    # Deskewed with the pose at each firing time the points lie on the room's surfaces (to within what the
    # pose held over a column's 35 us of laser stagger moves a point 4 m away at 1.5 rad/s)...
    assert np.max(distance_to_room(world_points(points, moving, 0.2))) < 1e-3
    # ...taken as if from the pose at the scan start, late points are rotated off them by omega * time.
    naive = world_points(points, held(moving(np.array([0.2]))[0]))
    assert np.mean(distance_to_room(naive[late])) > 0.05
    assert np.mean(distance_to_room(naive[points["time"] < 0.005])) < 0.005
    # The same scan at rest shows no such error, and the turning scan differs from it.
    rest = lidar.scan(box_room(), turning(0.0), 0.0, np.random.default_rng(0))
    assert np.max(distance_to_room(world_points(rest, turning(0.0)))) < 1e-4
    assert len(rest) == len(points)
    assert not np.allclose(rest["x"], points["x"], atol=0.01)


@pytest.mark.parametrize("bad", [{"azimuth_step_deg": 0.0}, {"azimuth_step_deg": float("nan")}, {"min_range": 200.0}])
def test_bad_settings_are_config_errors(bad):
    with pytest.raises(ConfigError):
        Vlp16(**bad)
