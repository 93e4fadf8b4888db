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
