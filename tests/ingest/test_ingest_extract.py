"""``mplog extract`` end to end on synthesized bags: outputs, accuracy, formats, and bad input."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from bagtools import Message, arc, command_messages, file_state, lab_scan, pointcloud, scan_messages, write_bag
from hang import HANG

from mplog.geometry import se2_relative, se3_to_se2
from mplog.io.bag import open_bag
from mplog.io.map_files import load_map
from mplog.io.series import read_poses
from mplog.io.topics import choose_ground_truth_topic
from mplog.io.tum import read_tum
from mplog.primitives.library import Library
from mplog.primitives.primitive import load_primitives
from mplog.timeseries import Trajectory

OUTPUTS = {"trajectory.tum", "trajectory_sensor.tum", "map.pgm", "map.yaml", "primitives.json", "summary.json"}
SIDE = {"commands.csv", "wheel_speeds.csv", "truth.json"}


def _truth(bag: Path) -> Trajectory:
    with open_bag(bag) as b:
        t, poses = read_poses(b, choose_ground_truth_topic(b).topic)
    return Trajectory(t, se3_to_se2(poses))


def test_extract_writes_every_output(extracted):
    out, result = extracted
    assert {p.name for p in out.iterdir()} == OUTPUTS | SIDE | {"results.mcap"}
    t, base = read_tum(out / "trajectory.tum")
    ts, sensor = read_tum(out / "trajectory_sensor.tum")
    assert np.array_equal(t, ts) and np.all(np.diff(t) > 0) and len(t) == len(result.trajectory)
    # The base follows the ground: on the level lab floor it stays within a centimetre and half a degree of it.
    assert np.abs(base[:, 2, 3]).max() < 0.01 and np.degrees(np.arccos(base[:, 2, 2].clip(-1, 1))).max() < 0.5
    assert np.abs(sensor[:, 2, 3] - 0.4).max() < 0.01  # the lidar sits 0.4 m above base_link, on the floor
    prims, meta = load_primitives(out / "primitives.json")
    assert len(prims) == len(result.primitives) > 0 and meta["samples"] == 5
    assert all(p.source.endswith("lab.mcap") and np.isfinite(p.start_time) for p in prims)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["format"] == "mplog.extract_summary" and summary["version"] == 1
    assert summary["topics"]["scans"]["name"] == "/velodyne_points"
    assert summary["topics"]["commands"]["name"] == "/cmd_vel"
    assert summary["extrinsic"]["source"] == "/tf_static"
    assert summary["clock"] == "auto"
    assert summary["clocks"]["/velodyne_points"]["clock"] == "header"
    assert summary["clocks"]["/cmd_vel"] == {"clock": "receive", "reason": "the message type has no header"}
    assert summary["scans"]["read"] == summary["scans"]["registered"] == summary["scans"]["deskewed"] == 80
    assert summary["primitives"]["count"] == len(prims)
    assert set(summary["timings"]) >= {"read", "odometry", "map", "primitives", "write", "total_extract"}
    grid = load_map(out / "map.yaml")
    assert grid.resolution == 0.05 and np.any(grid.data == 100) and np.any(grid.data == 0)


def test_results_mcap_holds_odometry_path_and_map_that_foxglove_reads(extracted):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out, result = extracted
    with (out / "results.mcap").open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        seen: dict[str, list] = {}
        for schema, channel, _, msg in reader.iter_decoded_messages():
            seen.setdefault(channel.topic, []).append((schema.name, msg))
    assert len(seen["/mplog/odometry"]) == len(result.trajectory)
    assert seen["/mplog/odometry"][0][0] == "nav_msgs/msg/Odometry"
    (path,) = seen["/mplog/path"]
    assert path[0] == "nav_msgs/msg/Path" and len(path[1].poses) == len(result.trajectory)
    (grid,) = seen["/mplog/map"]
    assert grid[0] == "nav_msgs/msg/OccupancyGrid" and grid[1].info.width == result.grid.shape[1]


def test_trajectory_matches_ground_truth(extracted, synth_bag, mplog):
    out, _ = extracted
    code, stdout, _ = mplog("eval", out / "trajectory.tum", "--gt", synth_bag, "--json")
    assert code == 0
    result = json.loads(stdout)
    assert result["ate_rmse_m"] < 0.05 and result["yaw_rmse_deg"] < 1.0
    code, stdout, _ = mplog("eval", out / "trajectory.tum", "--gt", synth_bag)
    assert code == 0 and stdout.startswith("ATE RMSE ") and "yaw RMSE" in stdout


def test_each_primitive_follows_the_ground_truth_motion(extracted, synth_bag):
    _, result = extracted
    truth = _truth(synth_bag)
    worst = 0.0
    for p in result.primitives:
        times = p.start_time + np.cumsum(p.dt)
        expected = se2_relative(truth.interpolate(np.array([p.start_time]))[0], truth.interpolate(times))
        worst = max(worst, float(np.hypot(*(p.path[:, :2] - expected[:, :2]).T).max()))
    assert worst < 0.05


def test_map_agrees_with_the_world(extracted, synth_bag):
    from scipy import ndimage

    from mplog.geometry import se2_transform_points
    from mplog.odometry.accuracy import trajectory_error
    from mplog.world import World

    _, result = extracted
    world = World.load("lab")
    align = np.array(trajectory_error(result.trajectory, _truth(synth_bag)).alignment)
    truth = world.occupancy_grid(0.05)
    distance = ndimage.distance_transform_edt(truth.data != 100) * truth.resolution

    def centres(value: int) -> np.ndarray:
        return se2_transform_points(align, result.grid.center_of(np.argwhere(result.grid.data == value)))

    rc = np.clip(truth.cell_of(centres(100)), 0, np.array(truth.shape) - 1)
    assert np.mean(distance[rc[:, 0], rc[:, 1]] <= 0.10) > 0.97  # obstacle cells lie on the world's obstacles
    # Free cells almost never lie inside an obstacle (by more than a cell's half-width).
    free = centres(0)
    inside = world.overlaps_square(free, 0.0) & world.overlaps_square(free, 0.0)
    assert np.mean(inside) < 0.01


def test_the_same_log_in_mcap_sqlite3_and_ros1_gives_the_same_results(synth_bags, extracted):
    from mplog.extraction import extract

    _, reference = extracted
    for fmt in ("db3", "bag1"):
        other = extract(synth_bags[fmt])
        assert np.array_equal(other.trajectory.t, reference.trajectory.t)
        assert np.allclose(other.trajectory.poses, reference.trajectory.poses, atol=1e-9)
        assert len(other.primitives) == len(reference.primitives)
        for a, b in zip(other.primitives, reference.primitives, strict=True):
            assert a.start_time == b.start_time and np.allclose(a.path, b.path, atol=1e-9)
            assert np.array_equal(a.commands, b.commands)


def test_info_names_the_topics_extract_would_use(synth_bag, mplog):
    code, out, _ = mplog("info", synth_bag)
    assert code == 0
    assert "scans: /velodyne_points" in out and "commands: /cmd_vel" in out and "ground truth: /ground_truth" in out
    code, out, _ = mplog("info", synth_bag, "--json")
    overview = json.loads(out)
    rates = {t["name"]: t["rate_hz"] for t in overview["topics"]}
    assert rates["/velodyne_points"] == pytest.approx(10.0, rel=0.01) and rates["/cmd_vel"] == pytest.approx(
        20.0, rel=0.01
    )
    assert overview["first_scan"]["per_point_times"] and overview["first_scan"]["points"] > 1000


# --- odd logs ----------------------------------------------------------------------------------------


def _static_scans(n: int, t0: float = 100.0, **fields_of) -> list[Message]:
    out = []
    for k in range(n):
        xyz, times = lab_scan(arc(0.0, 0.0, (0.5, 0.5, 0.0)), 0.0)
        fields = {"time": times.astype(np.float32)}
        fields.update({name: make(xyz, times) for name, make in fields_of.items()})
        out.append(
            Message(
                "/velodyne_points", "sensor_msgs/msg/PointCloud2", t0 + 0.1 * k, pointcloud(t0 + 0.1 * k, xyz, fields)
            )
        )
    return out


def _bag(tmp_path: Path, name: str, messages: list[Message]) -> Path:
    return write_bag(tmp_path / name, sorted(messages, key=lambda m: m.t))


def _rejects(mplog, tmp_path: Path, bag: Path, *args: str, match: str) -> None:
    """Exit code 2, one line on stderr that says ``match``, the input untouched, nothing written."""
    before = file_state(bag) if bag.exists() else None
    out = tmp_path / "out"
    code, stdout, stderr = mplog("extract", bag, "--output", out, *args)
    assert code == 2, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mplog: error: ") and match in lines[0], stderr
    assert "Traceback" not in stderr and stdout == ""
    assert (file_state(bag) if bag.exists() else None) == before
    assert not out.exists() or not any(out.iterdir())


def test_missing_bag(tmp_path, mplog):
    _rejects(mplog, tmp_path, tmp_path / "nothing.mcap", match="no such file")


def test_truncated_mcap_is_extracted_as_far_as_it_goes(tmp_path, mplog, synth_bag):
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(synth_bag.read_bytes()[: synth_bag.stat().st_size // 2])
    before = file_state(cut)
    code, _, stderr = mplog("extract", cut, "--output", tmp_path / "out")
    assert code == 0 and file_state(cut) == before
    assert "the file ends before its summary section" in stderr and "recovered" in stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert 20 <= summary["scans"]["read"] < 80
    assert any("recovered" in note for note in summary["notes"])
    short = tmp_path / "short"
    short.mkdir()
    (short / "cut.mcap").write_bytes(synth_bag.read_bytes()[:5000])  # not one whole message left
    _rejects(mplog, short, short / "cut.mcap", match="found no message")


def test_empty_bag(tmp_path, mplog):
    from bagtools import STORE
    from rosbags.rosbag2 import StoragePlugin, Writer

    bag = tmp_path / "empty"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        writer.add_connection("/velodyne_points", "sensor_msgs/msg/PointCloud2", typestore=STORE)
    _rejects(mplog, tmp_path, bag, match="the bag is empty")


def test_bag_without_a_scan_topic(tmp_path, mplog):
    bag = _bag(tmp_path, "cmds", command_messages(0.3, 0.0, 2.0))
    _rejects(mplog, tmp_path, bag, match="no lidar topic")


def test_command_topic_of_the_wrong_type(tmp_path, mplog, synth_bag):
    _rejects(mplog, tmp_path, synth_bag, "--cmd-topic", "/velodyne_points", match="commands must be")
    _rejects(mplog, tmp_path, synth_bag, "--cmd-topic", "/nope", match="no such topic")


def test_a_scan_that_arrives_late_is_skipped_and_counted(tmp_path, mplog):
    scans = _static_scans(6)
    scans[4].msg.header.stamp = scans[1].msg.header.stamp  # received in order, stamped out of order
    code, _, stderr = mplog("extract", _bag(tmp_path, "back", scans), "--output", tmp_path / "out")
    assert code == 0, stderr
    assert "1 scans skipped: stamped at or before the scan received before them" in stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["scans"]["late_skipped"] == 1 and summary["scans"]["read"] == 5


def test_a_single_scan(tmp_path, mplog):
    _rejects(mplog, tmp_path, _bag(tmp_path, "one", _static_scans(1)), match="odometry needs at least two")


def test_nan_and_infinite_points_are_dropped_and_counted(tmp_path, mplog):
    def poisoned(xyz, times):
        return None

    scans = _static_scans(5)
    for m in scans:
        data = m.msg.data.view(np.uint8).copy()
        floats = data.reshape(m.msg.width, m.msg.point_step)
        floats[::50, 0:4] = np.frombuffer(np.float32(np.nan).tobytes(), dtype=np.uint8)
        floats[1::50, 4:8] = np.frombuffer(np.float32(np.inf).tobytes(), dtype=np.uint8)
        m.msg.data = data
    bag = _bag(tmp_path, "nan", scans)
    before = file_state(bag)
    code, _, stderr = mplog("extract", bag, "--output", tmp_path / "out")
    assert code == 0 and file_state(bag) == before
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    expected = sum(len(range(0, m.msg.width, 50)) + len(range(1, m.msg.width, 50)) for m in scans)
    assert summary["points_dropped_nonfinite"] == expected and "NaN or infinite points dropped" in stderr


def test_scans_whose_points_share_one_time_do_not_crash(tmp_path):
    """Run in a subprocess: were the guard missing, KISS-ICP would abort the process (SIGABRT)."""
    scans = _static_scans(4)
    for m in scans:
        data = m.msg.data.copy().reshape(m.msg.width, m.msg.point_step)
        offset = next(f.offset for f in m.msg.fields if f.name == "time")
        data[:, offset : offset + 4] = np.frombuffer(np.float32(0.05).tobytes(), dtype=np.uint8)
        m.msg.data = data.reshape(-1)
    bag = _bag(tmp_path, "equal", scans)
    before = file_state(bag)
    run = subprocess.run(
        [sys.executable, "-m", "mplog", "extract", str(bag), "--output", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        cwd=Path(__file__).resolve().parents[2],
        env={"MPLOG_NO_PROGRESS": "1", "PATH": "/usr/bin:/bin"},
        timeout=HANG,
    )
    assert run.returncode == 0, run.stderr
    assert "4 of 4 scans registered without deskewing: all their points share one time" in run.stderr
    assert file_state(bag) == before
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["scans"]["not_deskewed"]["equal_times"] == 4


def test_without_commands_trajectory_and_map_are_still_written(tmp_path, mplog):
    bag = _bag(tmp_path, "scans", scan_messages(arc(0.3, 0.0, (-1.0, 0.0, 0.0)), 1.5))
    code, stdout, stderr = mplog("extract", bag, "--output", tmp_path / "out")
    assert code == 0
    assert "no motion primitives can be cut" in stderr and "no motion primitives" in stdout
    assert {p.name for p in (tmp_path / "out").iterdir()} == OUTPUTS - {"primitives.json"} | {
        "results.mcap",
        "robot.toml",
    }


def test_rerun_replaces_outputs_whole_and_a_failed_run_leaves_them(tmp_path, mplog, synth_bag):
    out = tmp_path / "out"
    code, stdout, _ = mplog("extract", synth_bag, "--output", out)
    assert code == 0 and "clusters" in stdout
    assert (out / "primitives.json").exists()
    library = Library.load(out / "library.json")  # extract clusters its primitives into a library by default
    assert len(library) >= 1 and library.provenance["sources"][0]["primitives_file"] == str(out / "primitives.json")
    scans_only = _bag(tmp_path, "scans", scan_messages(arc(0.3, 0.0, (-1.0, 0.0, 0.0)), 1.5))
    assert mplog("extract", scans_only, "--output", out)[0] == 0
    assert not (out / "primitives.json").exists()  # the previous run's primitives do not linger
    assert not (out / "library.json").exists()
    state = file_state(out)
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(synth_bag.read_bytes()[:100_000])
    assert mplog("extract", broken, "--output", out)[0] == 2
    assert file_state(out) == state  # nothing replaced, no half file, no staging folder left


def test_output_over_the_input_is_refused(tmp_path, mplog, synth_bag):
    bag = tmp_path / "results.mcap"
    shutil.copy(synth_bag, bag)
    before = file_state(bag)
    code, _, stderr = mplog("extract", bag, "--output", tmp_path)
    assert code == 2 and "would overwrite or write into the input bag" in stderr
    assert file_state(bag) == before


def test_real_husky_odometry_as_poses_and_commands(realdata, tmp_path, mplog):
    topic = "/husky_velocity_controller/odom"
    code, stdout, stderr = mplog(
        "extract",
        realdata / "husky_odom" / "test1.bag",
        "--pose-topic",
        topic,
        "--cmd-topic",
        topic,
        "-o",
        tmp_path / "h",
    )
    assert code == 0, stderr
    assert "measured twist" in stderr and "no map" in stdout
    prims, _ = load_primitives(tmp_path / "h" / "primitives.json")
    assert len(prims) > 300  # 395 s of driving
    t, _ = read_tum(tmp_path / "h" / "trajectory.tum")
    assert len(t) == 3952


@pytest.mark.slow
def test_one_registration_thread_repeats_the_trajectory_bit_for_bit(tmp_path, synth_bag):
    """In fresh processes (KISS-ICP fixes its thread count per process): ``--threads 1`` twice, same bytes."""
    outputs = []
    for name in ("a", "b"):
        out = tmp_path / name
        proc = subprocess.run(
            [sys.executable, "-m", "mplog", "extract", str(synth_bag), "--output", str(out), "--threads", "1",
             "--no-library"],
            capture_output=True, text=True, cwd=Path(__file__).resolve().parents[2],
            env={"MPLOG_NO_PROGRESS": "1", "PATH": "/usr/bin:/bin"}, timeout=HANG,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        outputs.append((out / "trajectory.tum").read_bytes())
    assert outputs[0] == outputs[1]


def test_a_negative_thread_count(tmp_path, mplog, synth_bag):
    _rejects(mplog, tmp_path, synth_bag, "--threads", "-1", match="--threads must be 0")
