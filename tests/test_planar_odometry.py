"""Planar lidar odometry, the trajectory's source and the mounting, on generated planar bags and real ones."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from planar_bags import MOUNT, PlanarLog, write_planar_log
from rosbags.rosbag1 import Writer as Writer1
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from mplog.errors import BagError, InputError
from mplog.extraction import ExtractOptions, extract
from mplog.geometry import se2_to_se3
from mplog.io.bag import open_bag
from mplog.io.topics import choose_odometry_topic
from mplog.odometry.accuracy import trajectory_error
from mplog.odometry.extrinsic import read_mounting
from mplog.odometry.ground import GroundMap
from mplog.odometry.planar import unicycle_step
from mplog.odometry.source import choose_source, mounting_notes, turning
from mplog.timeseries import Trajectory


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> dict[str, tuple[Path, Trajectory]]:
    folder = tmp_path_factory.mktemp("planar")
    variants = {
        "full": (PlanarLog(), "full.db3"),
        "sparse, 5 Hz, short reach": (PlanarLog(beams=90, rate=5.0, reach=3.5, seed=1), "sparse.db3"),
        "tf only, ROS 1": (PlanarLog(tf="tf", seed=2), "tf.bag"),
        "no tf": (PlanarLog(tf="none", seed=3), "none.mcap"),
        "slipping wheel": (PlanarLog(wheel_scale=1.2, seed=4), "slip.db3"),
    }
    return {name: (folder / file, write_planar_log(folder / file, log)) for name, (log, file) in variants.items()}


@pytest.mark.parametrize("variant", ["full", "sparse, 5 Hz, short reach", "tf only, ROS 1"])
@pytest.mark.parametrize("localization", ["kiss-icp", "fused"])
def test_planar_odometry_follows_the_drive(logs, variant: str, localization: str) -> None:
    bag, route = logs[variant]
    result = extract(bag, ExtractOptions(localization=localization))
    assert result.summary["localization"] == localization
    assert result.summary["extrinsic"]["source"] in ("/tf_static", "/tf")
    error = trajectory_error(result.trajectory, route)
    assert error.ate_rmse < 0.15, error
    inside = route.slice(result.trajectory.t[0], result.trajectory.t[-1])
    assert abs(result.trajectory.path_length() / inside.path_length() - 1.0) < 0.2
    # The lidar alone turns its own noise into turning on sparse, slow scans; the odometry's prior holds it.
    assert abs(turning(result.trajectory) / turning(inside) - 1.0) < (0.1 if localization == "fused" else 0.15)


def test_auto_fuses_a_planar_lidar_with_wheel_odometry_and_says_why(logs) -> None:
    result = extract(logs["full"][0])
    choice = result.summary["localization_choice"]
    assert choice["chosen"] == "fused" and choice["odometry_topic"] == "/odom"
    assert choice["planar_matcher"] and choice["against_wheel_odometry"]["path_length_ratio"] > 0.8
    assert any(n.startswith("trajectory: fused") for n in result.notes)


def test_a_lidar_that_beats_a_slipping_wheel_is_believed(logs) -> None:
    bag, route = logs["slipping wheel"]
    result = extract(bag, ExtractOptions(localization="fused"))
    against = result.summary["localization_choice"]["against_wheel_odometry"]
    assert against["path_length_ratio"] < 0.92  # the wheels claim 20% more than was driven
    assert trajectory_error(result.trajectory, route).ate_rmse < 0.15
    wheel = extract(bag, ExtractOptions(localization="wheel-odometry"))
    assert wheel.summary["localization"] == "wheel-odometry"
    assert wheel.trajectory.path_length() > 1.15 * route.path_length()


def test_a_missing_mounting_is_said_and_checked_against_the_motion(logs) -> None:
    result = extract(logs["no tf"][0], ExtractOptions(localization="kiss-icp"))
    assert result.summary["extrinsic"]["source"] == "assumed identity"
    notes = " ".join(result.notes)
    assert "facing forward" in notes
    assert "against its commands" in notes  # the lidar faces backwards: the robot seems to reverse


def test_the_motion_tells_a_sideways_mounting() -> None:
    t = np.arange(0.0, 10.0, 0.2)
    sideways = Trajectory(t, np.c_[np.zeros_like(t), 0.3 * t, np.zeros_like(t)])
    assert "sideways" in " ".join(mounting_notes(sideways, None, "assumed mounting"))
    ahead = Trajectory(t, np.c_[0.3 * t, np.zeros_like(t), np.zeros_like(t)])
    assert "agrees" in " ".join(mounting_notes(ahead, None, "assumed mounting"))


def test_the_unicycle_step_drops_what_a_wheeled_base_cannot_do() -> None:
    assert np.allclose(unicycle_step(np.array([0.1, 0.04, 0.0])), [0.1, 0.0, 0.0])
    arc = unicycle_step(np.array([0.1, 0.0, 0.2]))
    assert np.isclose(np.arctan2(arc[1], arc[0]), 0.1) and np.isclose(arc[2], 0.2)


def test_the_source_needs_what_it_names() -> None:
    assert choose_source("auto", "/points", False, "/odom", None).source == "kiss-icp"
    assert choose_source("auto", None, False, "/odom", None).source == "wheel-odometry"
    assert choose_source("auto", "/scan", True, None, None).source == "kiss-icp"
    with pytest.raises(BagError, match="nav_msgs/Odometry"):
        choose_source("fused", "/scan", True, None, None)
    with pytest.raises(InputError, match="not both"):
        choose_source("fused", "/scan", True, "/odom", "/pose")
    with pytest.raises(InputError, match="one of"):
        choose_source("lidar", "/scan", True, "/odom", None)


def test_ros1_tf_of_both_types_on_one_topic_gives_the_mounting(tmp_path: Path) -> None:
    store = get_typestore(Stores.ROS1_NOETIC)
    for name in ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage"):
        store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", name))
    T = store.types
    msg = T["tf2_msgs/msg/TFMessage"]
    vec, quat = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]

    def tf(parent: str, child: str, x: float) -> object:
        header = T["std_msgs/msg/Header"](
            seq=0, stamp=T["builtin_interfaces/msg/Time"](sec=1, nanosec=0), frame_id=parent
        )
        transform = T["geometry_msgs/msg/Transform"](
            translation=vec(x=x, y=0.0, z=0.2), rotation=quat(x=0.0, y=0.0, z=0.0, w=1.0)
        )
        return msg(
            transforms=[
                T["geometry_msgs/msg/TransformStamped"](header=header, child_frame_id=child, transform=transform)
            ]
        )

    path = tmp_path / "mixed.bag"
    with Writer1(path) as writer:
        tf2 = writer.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=store)
        tf1 = writer.add_connection("/tf", "tf/msg/tfMessage", typestore=store)
        writer.write(tf2, 1_000_000_000, store.serialize_ros1(tf("odom", "base_link", 0.0), "tf2_msgs/msg/TFMessage"))
        writer.write(tf1, 1_100_000_000, store.serialize_ros1(tf("base_link", "laser", 0.15), "tf2_msgs/msg/TFMessage"))
    with open_bag(path) as bag:
        assert bag.topics["/tf"].readable
        found = read_mounting(bag).extrinsic("base_link", "laser")
    assert found is not None and found[1] == "/tf" and np.isclose(found[0][0, 3], 0.15)


def test_the_wheel_odometry_is_never_the_ground_truth(logs) -> None:
    with open_bag(logs["full"][0]) as bag:
        choice = choose_odometry_topic(bag)
    assert choice is not None and choice.topic.name == "/odom"


def test_ground_cells_of_a_scan_with_nothing_below_the_sensor() -> None:
    ground = GroundMap(top=0.0)
    base, fitted = ground.follow(np.eye(4), np.array([[2.0, 0.0, 0.5], [0.0, 2.0, 0.6]]))
    assert not fitted and np.allclose(base, np.eye(4))


def test_the_mount_is_read_from_tf_alone(logs) -> None:
    with open_bag(logs["tf only, ROS 1"][0]) as bag:
        found = read_mounting(bag).extrinsic("base_link", "laser")
    assert found is not None and found[1] == "/tf"
    assert np.allclose(found[0], se2_to_se3(MOUNT), atol=1e-6)


@pytest.mark.parametrize("name", ["neato_square", "neato_teleop"])
def test_real_neato_logs_extract_with_the_defaults(realdata: Path, name: str) -> None:
    result = extract(realdata / name)
    s = result.summary
    assert s["topics"]["scans"]["name"] == "/scan"  # never /projected_stable_scan, already in odom
    assert s["localization"] == "fused" and s["extrinsic"]["source"] == "/tf_static"
    assert s["scans"]["registered"] >= 0.95 * s["scans"]["read"]
    against = s["localization_choice"]["against_wheel_odometry"]
    assert 0.8 < against["path_length_ratio"] < 1.25 and 0.9 < against["turning_ratio"] < 1.1
