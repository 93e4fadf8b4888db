"""Terrain: ramps and floor patches in the world description, the ray caster, the ground-truth grid and DART."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mplog.errors import ConfigError
from mplog.grid import OCCUPIED
from mplog.robot import Robot
from mplog.world import World

ROBOT = Robot.load("jackal")


def ramp_world(slope: float = 10.0, top: float = 1.0, width: float = 2.0, **extra) -> World:
    """A 10 m x 10 m floor with one ramp rising along +x at the origin (2 m inclines) and whatever ``extra`` adds."""
    doc = {
        "name": "ramp",
        "bounds": [-5.0, 5.0, -5.0, 5.0],
        "ramp": [{"center": [0.0, 0.0], "length": 2.0, "width": width, "slope_deg": slope, "top": top}],
    }
    doc.update(extra)
    return World.from_dict(doc)


def test_ramp_surface_ray_cast_and_normals_match_the_geometry():
    w = ramp_world()
    t = math.tan(math.radians(10.0))
    ramp = w.ramps[0]
    assert ramp.height == pytest.approx(2.0 * t) and ramp.run == pytest.approx(5.0)
    # Heights: the foot, half way up, the top, half way down, beside the ramp.
    xy = np.array([[-2.5, 0.0], [-1.5, 0.0], [0.3, 0.5], [1.5, -0.9], [0.0, 1.1]])
    assert np.allclose(w.ground_height(xy), [0.0, 1.0 * t, 2.0 * t, 1.0 * t, 0.0])
    # Straight down onto the incline and the top; level into the incline's face; sideways into a side.
    o = np.array([[-1.5, 0.0, 2.0], [0.0, 0.0, 2.0], [-4.0, 0.0, 0.1], [0.0, 3.0, 0.2]])
    d = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    hits = w.ray_hits(o, d, 50.0)
    assert np.allclose(hits.range, [2.0 - t, 2.0 - 2.0 * t, 1.5 + 0.1 / t, 2.0])
    assert np.all(hits.surface == w.first_ramp)
    incline = [-math.sin(math.radians(10.0)), 0.0, math.cos(math.radians(10.0))]
    assert np.allclose(hits.normal, [incline, [0, 0, 1], incline, [0, 1, 0]], atol=1e-9)
    # A ray that passes over the ramp lands on the floor behind it.
    over = w.ray_hits(np.array([[-4.0, 0.0, 1.0]]), np.array([[1.0, 0.0, -0.1]]) / math.hypot(1.0, 0.1), 50.0)
    assert over.surface[0] == 0 and over.range[0] == pytest.approx(10.0 * math.hypot(1.0, 0.1))


def test_a_rotated_ridge_is_cast_where_its_yaw_puts_it():
    w = World.from_dict(
        {
            "name": "ridge",
            "bounds": [-5, 5, -5, 5],
            "ramp": [{"center": [1.0, 1.0], "length": 1.0, "width": 1.0, "slope_deg": 6.0, "yaw": math.pi / 2}],
        }
    )
    top = math.tan(math.radians(6.0))
    # It rises along +y: its peak runs along x through (1, 1); half way up it is half as high.
    assert w.ground_height(np.array([[1.0, 1.0], [1.3, 0.5], [0.5, 1.0], [1.6, 1.0]])) == pytest.approx(
        [top, 0.5 * top, top, 0.0]
    )
    r = w.ray_cast(np.array([[1.2, 1.5, 1.0]]), np.array([[0.0, 0.0, -1.0]]), 10.0)
    assert r[0] == pytest.approx(1.0 - 0.5 * top)


def test_grid_keeps_the_ramp_free_and_its_high_open_sides_as_drop_offs():
    w = ramp_world()
    g = w.occupancy_grid(0.05)
    value = lambda x, y: g.value_at(np.array([x, y]))  # noqa: E731
    assert value(-2.0, 0.0) != OCCUPIED and value(0.0, 0.0) != OCCUPIED and value(1.5, 0.3) != OCCUPIED
    # The sides: a drop-off where they stand higher than a step, open near the foot where they do not.
    assert value(0.0, 0.99) == OCCUPIED and value(-1.0, -0.99) == OCCUPIED and value(0.0, 1.1) != OCCUPIED
    foot = -2.5 + 0.03 / math.tan(math.radians(10.0))
    assert value(foot - 0.1, 0.99) != OCCUPIED and value(foot + 0.1, 0.99) == OCCUPIED
    # A ramp steeper than the robot climbs is an obstacle as a whole.
    steep = ramp_world(slope=25.0).occupancy_grid(0.05)
    assert steep.value_at(np.array([0.0, 0.0])) == OCCUPIED and steep.value_at(np.array([-2.4, 0.0])) == OCCUPIED
    assert ramp_world(slope=25.0).occupancy_grid(0.05, max_slope_deg=26.0).value_at(np.array([0.0, 0.0])) != OCCUPIED


def test_patch_friction_where_covered_and_nan_elsewhere():
    w = ramp_world(
        patch=[
            {"name": "ice", "center": [3.0, 3.0], "size": [1.0, 2.0], "friction": 0.1, "yaw": math.pi / 2},
            {"name": "wet", "center": [3.0, -3.0], "size": [1.0, 1.0], "friction": 0.4},
        ]
    )
    mu = w.friction_at(np.array([[3.0, 3.0], [3.9, 3.0], [3.0, 3.9], [3.0, -3.0], [0.0, 0.0]]))
    assert mu[0] == 0.1 and mu[1] == 0.1 and np.isnan(mu[2]) and mu[3] == 0.4 and np.isnan(mu[4])
    assert w.friction_at(np.zeros((0, 2))).shape == (0,)
    # The description round-trips (bags carry it as the truth).
    assert World.from_dict(w.to_dict()) == w


def test_yard_has_both_ramps_and_three_patches_and_a_free_start():
    yard = World.load("yard")
    assert [r.slope_deg for r in yard.ramps] == [10.0, 6.0]
    assert sorted(p.name for p in yard.patches) == ["grass", "ice", "wet"]
    assert all(0.1 <= p.friction <= 0.5 for p in yard.patches)
    assert not yard.overlaps_square(np.zeros(2), 0.6)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"ramp": [{"center": [0, 0], "length": 2, "width": 1, "slope_deg": 35}]}, "slope 35 degrees is outside"),
        ({"patch": [{"center": [3, 3], "size": [1, 1], "friction": -0.2}]}, "friction -0.2 must be zero or positive"),
        ({"patch": [{"center": [0, 0], "size": [1, 1], "friction": 0.3}]}, "overlaps the ramp"),
        ({"ramp": [{"center": [0, 0], "length": 2, "width": 1}]}, "incomplete or invalid"),
    ],
)
def test_bad_terrain_is_a_config_error(change, message):
    doc = {
        "name": "bad",
        "bounds": [-5, 5, -5, 5],
        "ramp": [{"center": [0, 0], "length": 2, "width": 1, "slope_deg": 5}],
    }
    doc.update(change)
    with pytest.raises(ConfigError, match=message):
        World.from_dict(doc)


@pytest.mark.parametrize(
    "table",
    [
        "[[ramp]]\ncenter = [0, 0]\nlength = 2\nwidth = 1\nslope_deg = 31",
        "[[patch]]\ncenter = [3, 3]\nsize = [1, 1]\nfriction = -1",
    ],
)
def test_synth_refuses_bad_terrain_with_one_line_and_writes_nothing(tmp_path, mplog, table):
    world = tmp_path / "bad.toml"
    world.write_text(f'name = "bad"\n[room]\nsize = [8.0, 8.0]\n{table}\n')
    before = world.read_bytes()
    out = tmp_path / "out.mcap"
    code, _, err = mplog("synth", "--world", world, "--duration", "1", "--output", out)
    assert code == 2
    assert err.startswith("mplog: error: ") and len(err.strip().splitlines()) == 1
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]
    assert world.read_bytes() == before


# --- DART ------------------------------------------------------------------------------------


def _pitch(record) -> np.ndarray:
    return Rotation.from_matrix(record.pose_se3[:, :3, :3]).as_euler("ZYX")[:, 1]


def test_robot_climbs_a_10_degree_ramp_at_half_a_metre_a_second_and_comes_down():
    from mplog.sim.dart_robot import SkidSteerSim

    w = ramp_world(width=2.0)
    sim = SkidSteerSim(ROBOT, w, start=(-4.0, 0.0, 0.0))
    record = sim.step(0.5, 0.0, 18.0)
    x, z, pitch = record.pose_se3[:, 0, 3], record.pose_se3[:, 2, 3], _pitch(record)
    speed = np.gradient(x, record.t)
    up = (x > -1.8) & (x < -0.7)
    level = (x > -4.0) & (x < -3.0)
    # On the incline: pitched by the slope (nose up is negative pitch), lifted by the ramp under it, and
    # slower over the floor than on the level by the incline's cosine.
    assert np.allclose(np.degrees(pitch[up]), -10.0, atol=0.3)
    assert np.allclose(z[up], ROBOT.chassis_height + w.ground_height(np.c_[x[up], 0 * x[up]]) / 1.0, atol=0.02)
    assert np.median(speed[up]) == pytest.approx(0.5 * math.cos(math.radians(10.0)), abs=0.01)
    assert np.median(speed[level]) == pytest.approx(0.5, abs=0.01)
    assert z.max() == pytest.approx(ROBOT.chassis_height + w.ramps[0].height, abs=0.02)
    assert x[-1] > 3.0 and abs(z[-1] - ROBOT.chassis_height) < 0.01, "over the top and down the far side"
    assert abs(record.pose_se3[-1, 1, 3]) < 0.1 and not record.collided


def test_robot_placed_on_a_ramp_stands_on_it_and_holds():
    from mplog.sim.dart_robot import SkidSteerSim

    sim = SkidSteerSim(ROBOT, ramp_world(), start=(-1.5, 0.0, 0.0))
    record = sim.step(0.0, 0.0, 1.0)
    assert np.allclose(np.degrees(_pitch(record)), -10.0, atol=0.3)
    assert np.ptp(record.pose_se3[:, 0, 3]) < 0.005, "it does not slide down"


def test_an_ice_patch_lets_the_wheels_slip_where_the_floor_does_not():
    from mplog.sim.dart_robot import SkidSteerSim

    ice = [{"name": "ice", "center": [0.0, -3.0], "size": [3.0, 1.5], "friction": 0.1}]
    w = ramp_world(patch=ice)
    reached = {}
    for name, y in (("floor", 3.0), ("ice", -3.0)):
        sim = SkidSteerSim(ROBOT, w, start=(-1.0, y, 0.0))
        record = sim.step(1.5, 0.0, 0.3)
        reached[name] = record.pose_se3[-1, 0, 3] + 1.0
    # 0.3 s of a sharp start: friction 0.1 caps the acceleration near 1 m/s^2 (4.5 cm), the floor does not.
    assert reached["ice"] < 0.06 < 0.1 < reached["floor"]
