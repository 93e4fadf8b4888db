"""mplog info off a terminal: topic names are never cut, and a bag without usable scans says why."""

from __future__ import annotations

from bagtools import STORE, Message, command_messages, header, write_bag


def _laser_scan(t: float):
    msg = STORE.types["sensor_msgs/msg/LaserScan"]
    import numpy as np

    ranges = np.full(360, 2.0, dtype=np.float32)
    return msg(
        header=header(t, "laser"),
        angle_min=-3.14,
        angle_max=3.14,
        angle_increment=0.0175,
        time_increment=0.0,
        scan_time=0.1,
        range_min=0.1,
        range_max=30.0,
        ranges=ranges,
        intensities=np.zeros(0, dtype=np.float32),
    )


def test_a_2d_lidar_bag_uses_its_laser_scans(tmp_path, mplog):
    scans = [
        Message("/scan", "sensor_msgs/msg/LaserScan", 100.0 + 0.1 * k, _laser_scan(100.0 + 0.1 * k)) for k in range(5)
    ]
    bag = write_bag(tmp_path / "laser", scans + command_messages(0.3, 0.0, 0.5))
    code, out, err = mplog("info", bag)
    assert code == 0, err
    assert "scans: /scan (sensor_msgs/msg/LaserScan)" in out


def test_a_bag_without_usable_scans_says_why(tmp_path, mplog):
    point = STORE.types["geometry_msgs/msg/PointStamped"]
    position = STORE.types["geometry_msgs/msg/Point"]
    clicks = [
        Message(
            "/clicked_point",
            "geometry_msgs/msg/PointStamped",
            100.0 + k,
            point(header(100.0 + k, "map"), position(1.0, 2.0, 0.0)),
        )
        for k in range(3)
    ]
    bag = write_bag(tmp_path / "clicks", clicks + command_messages(0.3, 0.0, 0.5))
    code, out, err = mplog("info", bag)
    assert code == 0, err
    assert "scans: none: /clicked_point (geometry_msgs/msg/PointStamped) is not a scan type extract reads" in out


def test_long_topic_names_are_printed_whole_without_a_terminal(tmp_path, mplog):
    name = "/a_robot_with_a_long_namespace/base_controller/teleop_twist_joy_node/cmd_vel_unstamped_out"
    commands = [Message(name, m.msgtype, m.t, m.msg) for m in command_messages(0.3, 0.0, 1.0)]
    bag = write_bag(tmp_path / "long", commands)
    code, out, _ = mplog("info", bag)
    assert code == 0
    assert name in out, out
    assert (
        "scans: none: the bag has no sensor_msgs/msg/PointCloud2 or velodyne_msgs/msg/VelodyneScan "
        "or sensor_msgs/msg/LaserScan topic" in out
    )
