"""Reading bags in every format, topic choice, and point clouds with every per-point time spelling."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from bagtools import STORE, Message, command_messages, pointcloud, write_bag

from mplog.errors import BagError
from mplog.io.bag import open_bag, resolve_bag_path
from mplog.io.messages import message_time
from mplog.io.pointcloud import VelodyneDecoder, decode_pointcloud2
from mplog.io.topics import choose_command_topic, choose_scan_topic


def test_real_velodyne_packets_decode_to_about_14800_points(realdata):
    bag_path = realdata / "nebula_vlp16"
    with open_bag(bag_path) as bag:
        assert bag.storage == "sqlite3"
        assert choose_scan_topic(bag).topic.name == "/velodyne_packets"
        decoder = VelodyneDecoder()
        scans = [decoder.decode(m, message_time(m, t, "header")) for _, t, m in bag.messages(["/velodyne_packets"])]
    assert len(scans) == 4
    counts = [len(s) for s in scans]
    # The nebula driver's own decoding of the last scan holds 14,831 points (SOURCES.md).
    assert all(14_600 <= n <= 15_000 for n in counts), counts
    for s in scans:
        assert s.times is not None and 0.095 < s.times.max() < 0.105  # one 10 Hz revolution
        assert np.all(np.isfinite(s.points)) and s.frame_id == "velodyne"
    assert all(b.start > a.start for a, b in itertools.pairwise(scans))


def test_real_db3_file_and_folder_read_the_same(realdata):
    folder = realdata / "nebula_vlp16"
    (db3,) = folder.glob("*.db3")
    with open_bag(folder) as a, open_bag(db3) as b:
        assert a.topics == b.topics and a.message_count == b.message_count == 4


def test_real_ros1_cloud_with_time_sec_and_time_nsec(realdata):
    with open_bag(realdata / "embag_luminar" / "test.bag") as bag:
        assert bag.storage == "ros1"
        _, t, msg = next(iter(bag.messages(["/luminar_pointcloud"])))
        scan = decode_pointcloud2(msg, message_time(msg, t, "header"))
    assert {f.name for f in msg.fields} >= {"time_sec", "time_nsec"}
    assert len(scan) > 30_000 and scan.times is not None
    assert 0.05 < scan.times.max() < 0.11  # a sweep, not absolute epoch seconds
    assert abs(scan.end - message_time(msg, t, "header")) < 0.11


def _times_cloud(name: str, values: np.ndarray, t: float = 50.0):
    xyz = np.random.default_rng(0).normal(size=(values.size, 3))
    return pointcloud(t, xyz, {name: values})


@pytest.mark.parametrize(
    ("name", "values", "span"),
    [
        ("time", np.linspace(0.0, 0.1, 100, dtype=np.float32), 0.1),  # velodyne: float s from the stamp
        ("t", np.linspace(0, 99_000_000, 100).astype(np.uint32), 0.099),  # ouster: uint32 ns
        ("timestamp", np.linspace(1.7e9, 1.7e9 + 0.1, 100), 0.1),  # hesai: float64 absolute s
        ("time_stamp", np.linspace(0, 50_000_000, 100).astype(np.uint32), 0.05),  # nebula: uint32 ns
        ("offset_time", np.linspace(0, 100_000_000, 100).astype(np.uint32), 0.1),  # livox: uint32 ns
        ("time", np.linspace(-0.1, 0.0, 100, dtype=np.float32), 0.1),  # ROS1 velodyne: negative offsets
    ],
)
def test_per_point_time_spellings_become_seconds_since_scan_start(name, values, span):
    scan = decode_pointcloud2(_times_cloud(name, values), 50.0)
    assert scan.times is not None
    assert scan.times.min() == 0.0
    assert scan.times.max() == pytest.approx(span, abs=1e-6)


def test_absolute_point_times_fix_the_scan_start():
    ns = np.linspace(1_700_000_010_000_000_000, 1_700_000_010_100_000_000, 50).astype(np.int64)
    sec, nsec = (ns // 1_000_000_000).astype(np.uint32), (ns % 1_000_000_000).astype(np.uint32)
    xyz = np.ones((50, 3))
    msg = pointcloud(1_700_000_010.1, xyz, {"time_sec": sec, "time_nsec": nsec})
    scan = decode_pointcloud2(msg, 1_700_000_010.1)
    assert scan.start == pytest.approx(1_700_000_010.0, abs=1e-6)
    assert scan.end == pytest.approx(1_700_000_010.1, abs=1e-6)


def test_cloud_without_time_field_has_no_times_and_nan_points_are_dropped():
    xyz = np.random.default_rng(1).normal(size=(40, 3))
    xyz[3] = np.nan
    xyz[7, 1] = np.inf
    scan = decode_pointcloud2(pointcloud(5.0, xyz, {}), 5.0)
    assert scan.times is None and scan.start == scan.end == 5.0
    assert len(scan) == 38 and scan.dropped == 2
    assert np.allclose(scan.points, np.delete(xyz, [3, 7], axis=0).astype(np.float32))


def test_organized_cloud_with_row_padding_and_big_endian():
    xyz = np.arange(24, dtype=np.float32).reshape(8, 3)
    msg = pointcloud(1.0, xyz, {})
    # Reshape into 2 rows of 4 points, each row padded with 6 bytes, written big-endian.
    big = np.frombuffer(xyz.astype(">f4").tobytes(), dtype=np.uint8).reshape(2, 4 * 3 * 4)
    rows = np.hstack([big, np.zeros((2, 6), dtype=np.uint8)])
    msg.height, msg.width, msg.row_step, msg.is_bigendian = 2, 4, rows.shape[1], True
    msg.data = rows.reshape(-1)
    scan = decode_pointcloud2(msg, 1.0)
    assert np.array_equal(scan.points, xyz.astype(np.float64))


def test_topics_are_chosen_by_type_and_name_and_alternatives_are_named(tmp_path):
    cloud = pointcloud(100.0, np.ones((10, 3)), {})
    messages = [
        Message("/front/points", "sensor_msgs/msg/PointCloud2", 100.0, cloud),
        Message("/velodyne_points", "sensor_msgs/msg/PointCloud2", 100.0, cloud),
        *command_messages(0.3, 0.0, 1.0),
        *[Message("/joy/cmd_vel", m.msgtype, m.t, m.msg) for m in command_messages(0.1, 0.0, 0.5)],
    ]
    bag_path = write_bag(tmp_path / "two", messages)
    with open_bag(bag_path) as bag:
        scans, commands = choose_scan_topic(bag), choose_command_topic(bag)
        assert scans.topic.name == "/velodyne_points" and scans.others == ("/front/points",)
        assert "--scan-topic" in scans.note("scans")
        assert commands.topic.name == "/cmd_vel" and commands.others == ("/joy/cmd_vel",)
        assert choose_scan_topic(bag, "/front/points").topic.name == "/front/points"
        with pytest.raises(BagError, match="is a sensor_msgs/msg/PointCloud2 topic; commands must be"):
            choose_command_topic(bag, "/velodyne_points")
        with pytest.raises(BagError, match="no such topic"):
            choose_command_topic(bag, "/nope")


def _file(path, data: bytes):
    path.write_bytes(data)
    return path


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda p: p / "missing.mcap", "no such file"),
        (lambda p: _file(p / "empty.mcap", b""), "the file is empty"),
        (lambda p: _file(p / "junk.mcap", b"hello world" * 10), "not an MCAP file"),
        (lambda p: _file(p / "junk.bag", b"hello world" * 10), "not a ROS 1 bag"),
        (lambda p: _file(p / "notes.txt", b"x"), "not a bag"),
        (lambda p: (p / "folder").mkdir() or p / "folder", "without metadata.yaml"),
    ],
)
def test_unreadable_paths_are_bag_errors(tmp_path, make, message):
    with pytest.raises(BagError, match=message):
        open_bag(make(tmp_path))


def test_truncated_mcap_is_recovered_up_to_the_cut_with_a_note(tmp_path, synth_bags):
    mcap = synth_bags["mcap"]  # about 4 chunks of 1 MiB
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(mcap.read_bytes()[: mcap.stat().st_size * 3 // 4])
    with open_bag(mcap) as whole:
        total = whole.message_count
    with open_bag(cut) as bag:
        got = list(bag.messages(list(bag.topics)))
        assert total // 3 < len(got) < total and bag.message_count == len(got)
        assert any("recovered" in n and "`mcap recover`" in n for n in bag.notes)
    cut.write_bytes(mcap.read_bytes()[:40])  # the header alone: nothing to recover
    with pytest.raises(BagError, match="found no message"):
        open_bag(cut)


def test_bag_folder_resolution(tmp_path):
    folder = write_bag(tmp_path / "b", command_messages(0.2, 0.0, 0.5), storage="sqlite3")
    assert resolve_bag_path(folder) == folder  # has metadata.yaml
    (folder / "metadata.yaml").unlink()
    assert resolve_bag_path(folder).suffix == ".db3"  # the one storage file inside


def test_typestore_is_rosbags_humble():
    # The helpers write with the same store the reader falls back on for bags without definitions.
    assert "sensor_msgs/msg/PointCloud2" in STORE.fielddefs
