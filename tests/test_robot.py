from pathlib import Path

import numpy as np
import pytest

from mplog.errors import ConfigError
from mplog.robot import Robot


def test_jackal_defaults():
    r = Robot.load("jackal")
    assert r.wheel_radius == pytest.approx(0.098)
    assert r.track_width == pytest.approx(0.376)
    assert r.wheelbase == pytest.approx(0.262)
    assert r.lidar_xyz[2] == pytest.approx(0.40)
    assert r.max_wheel_speed * r.wheel_radius == pytest.approx(2.0, rel=0.01)


def test_kinematics_roundtrip():
    r = Robot.load()
    v, w = np.array([0.5, 0.0, -0.2]), np.array([0.0, 1.0, 0.4])
    wheels = r.twist_to_wheel_speeds(v, w)
    assert np.allclose(r.wheel_speeds_to_twist(wheels[:, 0], wheels[:, 1]), np.stack([v, w], -1))
    # Straight ahead: both sides at v / r. Turning left: the right side is faster.
    assert np.allclose(wheels[0], 0.5 / 0.098)
    assert wheels[1, 1] > 0 > wheels[1, 0]
    # A larger effective track asks for more wheel speed difference for the same yaw rate.
    scaled = r.twist_to_wheel_speeds(0.0, 1.0, track_scale=1.5)
    assert np.allclose(scaled, 1.5 * wheels[1])


def test_roundtrip_through_dict():
    r = Robot.load()
    assert Robot.from_dict(r.to_dict()) == r


def test_bad_robot_files(tmp_path):
    with pytest.raises(ConfigError, match="unknown robot"):
        Robot.load("no_such_robot")
    with pytest.raises(ConfigError, match="does not exist"):
        Robot.load(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[kinematics]\nwheel_radius = 0.1\n")
    with pytest.raises(ConfigError, match="incomplete"):
        Robot.load(bad)
    neg = tmp_path / "neg.toml"
    doc = Path(Robot.load().source).read_text().replace("0.098", "-0.098")
    neg.write_text(doc)
    with pytest.raises(ConfigError, match="wheel_radius must be a positive"):
        Robot.load(neg)


@pytest.mark.parametrize("name", ["jackal", "husky", "neato", "turtlebot3_burger", "turtlebot3_waffle"])
def test_every_built_in_robot_names_its_source_and_reads_back(name):
    robot = Robot.load(name)
    header = Path(robot.source).read_text().split("\nname")[0]
    assert "github.com" in header or "spec sheet" in header or "jackal_description" in header
    assert Robot.from_dict(robot.to_dict()) == robot
    assert robot.footprint_radius >= np.hypot(0.5 * robot.length, 0.5 * robot.width) - 1e-12
    assert robot.max_wheel_speed * robot.wheel_radius == pytest.approx(robot.max_linear_speed, rel=0.02)


def test_a_differential_drive_has_one_axle_and_casters_and_a_skid_steer_four_wheels():
    burger = Robot.load("turtlebot3_burger")
    assert burger.drive == "differential" and len(burger.casters) == 1
    assert np.allclose(burger.wheel_hubs, [[0.0, 0.08, 0.023], [0.0, -0.08, 0.023]])
    # The body sits behind base_link: the footprint is shifted, and the radius that holds it grows.
    assert burger.footprint[:, 0].min() == pytest.approx(-0.032 - 0.07)
    assert burger.footprint_radius == pytest.approx(np.hypot(0.102, 0.07))
    assert Robot.load("husky").wheel_hubs.shape == (4, 3)
    with pytest.raises(ConfigError, match="needs at least one"):
        Robot.from_dict({**burger.to_dict(), "caster": []})


def test_a_generic_robot_from_a_one_line_spec():
    robot = Robot.load("differential:wheel_radius=0.05,track_width=0.3,max_linear_speed=0.5,length=0.4,width=0.35")
    assert robot.drive == "differential" and robot.casters and robot.wheel_radius == 0.05
    assert robot.max_wheel_speed == pytest.approx(10.0) and robot.max_angular_speed == pytest.approx(2 * 0.5 / 0.3)
    skid = Robot.load("skid-steer:wheel_radius=0.1,track_width=0.4,max_linear_speed=1,length=0.6,width=0.5,mass=30")
    assert skid.wheelbase == pytest.approx(0.36) and skid.mass == 30.0 and not skid.casters
    for bad, message in (
        ("tracked:wheel_radius=0.1", "start with one of"),
        ("differential:wheel_radius=0.1", "missing track_width"),
        ("differential:wheel_radius=x", "not KEY=NUMBER"),
        (
            "differential:wheel_radius=0.05,track_width=0.3,max_linear_speed=0.5,length=0.4,width=0.3,colour=1",
            "unknown",
        ),
    ):
        with pytest.raises(ConfigError, match=message):
            Robot.load(bad)


def test_an_unnamed_robot_is_an_assumed_jackal_and_limits_only_come_down():
    assumed = Robot.load(None)
    assert assumed == Robot.load("jackal") and "assumed" in assumed.assumed and not Robot.load("jackal").assumed
    neato = Robot.load("neato")
    capped = neato.with_limits(0.25, 3.0, "from a log")
    assert capped.max_linear_speed == 0.25 and capped.max_angular_speed == neato.max_angular_speed
    assert capped.max_wheel_speed == pytest.approx(0.25 / 0.035) and "from a log" in capped.source
    assert neato.with_limits(0.5, None) is neato


def test_a_description_written_as_toml_reads_back(tmp_path):
    for name in ("neato", "jackal"):
        path = tmp_path / f"{name}.toml"
        path.write_text(Robot.load(name).to_toml())
        assert Robot.load(path) == Robot.load(name)
