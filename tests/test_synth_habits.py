"""Sensor and log habits of real robots as synth options: what each writes, and what extraction does with it
(it copes, or it says in one line what is wrong and what to pass)."""

import json
from pathlib import Path

import numpy as np
import pytest
from mplog_cli import invoke
from rosbags.highlevel import AnyReader
from test_synth import read_bag, stamp_ns

from mplog.io.tum import read_tum
from mplog.sim.habits import DROPOUT_BASE, DROPOUT_DARK, JOYSTICK_GAPS, MUX_INPUT, MUX_OUTPUT, MUX_OVERRIDDEN
from mplog.sim.synth import START_NS

SHORT = ["--world", "lab", "--seed", "2", "--duration", "4", "--azimuth-step", "2"]
HABITS = {
    "clean": [],
    "dropout": ["--lidar-dropout"],
    "drop_scans": ["--drop-scans", "0.3"],
    "jitter": ["--stamp-jitter", "0.01"],
    "offset": ["--lidar-clock-offset", "0.5"],
    "joystick": ["--joystick"],
    "mux": ["--twist-mux"],
    "frozen": ["--frozen-stamps", "/velodyne_points"],
    "imu": ["--imu"],
}


@pytest.fixture(scope="module")
def bags(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("habits")
    made = {}
    for name, args in HABITS.items():
        made[name] = folder / f"{name}.mcap"
        assert invoke("synth", *SHORT, *args, "-o", made[name]) == 0, name
    return made


def extract(bag: Path, out: Path, *args: str) -> dict:
    assert invoke("extract", bag, "-o", out, "--no-library", "--threads", "1", *args) == 0
    return json.loads((out / "summary.json").read_text())


def ate(out: Path, bag: Path, capsys) -> float:
    capsys.readouterr()
    assert invoke("eval", out / "trajectory.tum", "--gt", bag, "--json") == 0
    return json.loads(capsys.readouterr().out)["ate_rmse_m"]


def truth_of(bag: Path) -> dict:
    with AnyReader([bag]) as reader:
        (conn,) = [c for c in reader.connections if c.topic == "/mplog/truth"]
        (_, _, raw), *_ = reader.messages(connections=[conn])
        return json.loads(reader.deserialize(raw, conn.msgtype).data)


def test_each_habit_is_named_in_help_and_recorded_in_the_truth(bags, capsys):
    assert invoke("synth", "--help") == 0
    text = capsys.readouterr().out
    for flag in ("--lidar-dropout", "--drop-scans", "--stamp-jitter", "--lidar-clock-offset", "--joystick",
                 "--twist-mux", "--frozen-stamps", "--imu"):  # fmt: skip
        assert flag in text
    assert "habits" not in truth_of(bags["clean"]), "a clean log's truth reads as before"
    habits = {name: truth_of(bags[name])["habits"] for name in HABITS if name != "clean"}
    assert habits["dropout"]["lidar_dropout"] and habits["dropout"]["lidar_dropout_model"]["base"] == DROPOUT_BASE
    assert habits["drop_scans"]["scan_drop"] == 0.3 and habits["jitter"]["stamp_jitter"] == 0.01
    assert habits["offset"]["lidar_clock_offset"] == 0.5 and habits["joystick"]["joystick"]
    assert habits["mux"]["twist_mux"] == {"driving": MUX_INPUT, "overridden": MUX_OVERRIDDEN, "output": MUX_OUTPUT}
    assert habits["frozen"]["frozen_stamps"] == "/velodyne_points" and habits["imu"]["imu"]


def test_the_habits_leave_the_motion_alone(bags):
    """The habits draw from their own stream: the same seed drives the robot the same way."""
    clean = read_bag(bags["clean"])["/ground_truth"]
    for name in ("dropout", "drop_scans", "jitter", "offset", "mux", "frozen", "imu"):
        assert [raw for _, _, raw in read_bag(bags[name])["/ground_truth"]] == [raw for _, _, raw in clean], name


def test_dropouts_miss_about_a_tenth_more_at_low_intensity_and_extraction_copes(bags, tmp_path, capsys):
    clean, dropped = (read_bag(bags[n])["/velodyne_points"] for n in ("clean", "dropout"))
    full, kept = (sum(m.width for _, m, _ in scans) for scans in (clean, dropped))
    assert 1 - DROPOUT_DARK - 0.01 < kept / full < 1 - DROPOUT_BASE + 0.01
    extract(bags["dropout"], tmp_path / "d")
    assert ate(tmp_path / "d", bags["dropout"], capsys) < 0.05


def test_dropped_scans_leave_gaps_the_extraction_bridges(bags, tmp_path, capsys):
    times = [t for t, _, _ in read_bag(bags["drop_scans"])["/velodyne_points"]]
    assert 20 <= len(times) < 40 and max(np.diff(times)) >= 2e8, "at least one 0.1 s slot empty"
    summary = extract(bags["drop_scans"], tmp_path / "s")
    assert summary["scans"]["registered"] == len(times)
    assert ate(tmp_path / "s", bags["drop_scans"], capsys) < 0.05


def test_jittered_stamps_are_off_the_bag_times_and_extraction_copes(bags, tmp_path, capsys):
    scans = read_bag(bags["jitter"])["/velodyne_points"]
    error = np.array([stamp_ns(m) - t for t, m, _ in scans]) * 1e-9
    assert 0.004 < error.std() < 0.02 and abs(error.mean()) < 0.01
    extract(bags["jitter"], tmp_path / "j")
    assert ate(tmp_path / "j", bags["jitter"], capsys) < 0.05


def test_a_lidar_clock_offset_shifts_the_trajectory_and_receive_times_undo_it(bags, tmp_path, capsys):
    scans = read_bag(bags["offset"])["/velodyne_points"]
    assert all(stamp_ns(m) - t == 500_000_000 for t, m, _ in scans)
    extract(bags["offset"], tmp_path / "h", "--clock", "header")
    t, _ = read_tum(tmp_path / "h" / "trajectory.tum")
    extract(bags["offset"], tmp_path / "r", "--clock", "receive")
    t_receive, _ = read_tum(tmp_path / "r" / "trajectory.tum")
    assert np.allclose(t - t_receive, 0.5, atol=1e-6), "header clock: the poses are 0.5 s late against the commands"
    assert ate(tmp_path / "r", bags["offset"], capsys) < 0.05 < ate(tmp_path / "h", bags["offset"], capsys)


def test_joystick_commands_are_unstamped_and_irregular_and_extraction_reads_them(bags, tmp_path):
    bag = read_bag(bags["joystick"])
    assert bag["_types"]["/cmd_vel"] == "geometry_msgs/msg/Twist"
    gaps = np.diff([t for t, _, _ in bag["/cmd_vel"]]) * 1e-9
    assert gaps.min() >= JOYSTICK_GAPS[0] - 1e-9 and gaps.max() <= JOYSTICK_GAPS[1] + 1e-9 and gaps.std() > 0.02
    summary = extract(bags["joystick"], tmp_path / "k")
    assert summary["commands"]["messages"] == len(bag["/cmd_vel"]) and summary["primitives"]["count"] >= 1


def test_a_twist_mux_is_read_from_the_topic_that_reaches_the_wheels(bags, tmp_path, capsys):
    bag = read_bag(bags["mux"])
    driving = [(t, m.linear.x, m.angular.z) for t, m, _ in bag[MUX_INPUT]]
    assert [(t, m.linear.x, m.angular.z) for t, m, _ in bag[MUX_OUTPUT]] == driving
    assert {(m.linear.x, m.angular.z) for _, m, _ in bag[MUX_OVERRIDDEN]} == {(0.1, 0.3)}
    summary = extract(bags["mux"], tmp_path / "m", "--cmd-topic", MUX_OVERRIDDEN)
    assert summary["topics"]["commands"]["name"] == MUX_OVERRIDDEN, "--cmd-topic decides"
    summary = extract(bags["mux"], tmp_path / "n")
    assert summary["topics"]["commands"]["name"] == MUX_OUTPUT, "without it, the base controller's input"


def test_frozen_scan_stamps_fall_back_to_receive_times_and_a_forced_header_clock_is_refused(bags, tmp_path, capsys):
    scans = read_bag(bags["frozen"])["/velodyne_points"]
    assert {stamp_ns(m) for _, m, _ in scans} == {START_NS}
    summary = extract(bags["frozen"], tmp_path / "g")
    assert summary["clocks"]["/velodyne_points"]["clock"] == "receive"
    assert ate(tmp_path / "g", bags["frozen"], capsys) < 0.05
    capsys.readouterr()
    assert invoke("extract", bags["frozen"], "-o", tmp_path / "f", "--no-library", "--clock", "header") == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "try --clock receive" in err
    assert not (tmp_path / "f").exists()


def test_the_imu_reads_gravity_and_the_turn_with_noise_and_bias(bags, tmp_path):
    bag = read_bag(bags["imu"])
    assert bag["_types"]["/imu/data"] == "sensor_msgs/msg/Imu"
    imu = [m for _, m, _ in bag["/imu/data"]]
    odom = [m for _, m, _ in bag["/ground_truth"]]
    assert len(imu) == len(odom) == 200 and imu[0].orientation_covariance[0] == -1.0
    accel_z = np.array([m.linear_acceleration.z for m in imu])
    gyro_z = np.array([m.angular_velocity.z for m in imu])
    true_z = np.array([m.twist.twist.angular.z for m in odom])
    assert abs(np.median(accel_z) - 9.81) < 0.3
    error = gyro_z - true_z
    assert 0.003 < np.std(error) < 0.01 and abs(np.mean(error)) < 0.05, "white noise about a constant bias"
    summary = extract(bags["imu"], tmp_path / "i")
    assert summary["topics"]["commands"]["name"] == "/cmd_vel", "the extraction leaves the IMU alone"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--drop-scans", "1.5"], "--drop-scans 1.5: give a probability"),
        (["--stamp-jitter", "-1"], "--stamp-jitter -1 s: give 0 to 0.05 s"),
        (["--frozen-stamps", "/nope"], "--frozen-stamps /nope: not a stamped topic of this log"),
        (["--frozen-stamps", "/cmd_vel"], "--frozen-stamps /cmd_vel: not a stamped topic"),
        (["--joystick", "--stamped"], "joystick and twist_mux commands are unstamped Twist"),
    ],
)
def test_bad_habit_options_are_one_line(tmp_path, capsys, args, message):
    out = tmp_path / "bad.mcap"
    assert invoke("synth", "--duration", "1", *args, "-o", out) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and not out.exists()
