"""mplog synth end to end: bag contents and rates in three formats, determinism, scripts, bad input."""

import json
from pathlib import Path

import numpy as np
import pytest
from mplog_cli import invoke
from rosbags.highlevel import AnyReader

from mplog.geometry import quaternion_to_yaw
from mplog.sim.faults import Faults
from mplog.sim.lidar import POINT_DTYPE
from mplog.sim.synth import START_NS, WHEEL_JOINTS
from mplog.world import World

TYPES = {
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/velodyne_points": "sensor_msgs/msg/PointCloud2",
    "/ground_truth": "nav_msgs/msg/Odometry",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/mplog/wheel_commands": "sensor_msgs/msg/JointState",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/mplog/truth": "std_msgs/msg/String",
}
RATES = {"/cmd_vel": 20, "/velodyne_points": 10, "/ground_truth": 50, "/joint_states": 50}
SECONDS = 2.0
FAST = ["--duration", str(SECONDS), "--azimuth-step", "4"]


def run_mplog(capsys, *args: str) -> tuple[int, str, str]:
    code = invoke(*args)
    out, err = capsys.readouterr()
    return code, out, err


def read_bag(path: Path) -> dict[str, list[tuple[int, object, bytes]]]:
    """Messages per topic: (bag time, message, raw bytes)."""
    out: dict[str, list] = {}
    with AnyReader([path]) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype), bytes(raw)))
        out["_types"] = {c.topic: c.msgtype for c in reader.connections}
    return out


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    """One short synthesized bag per format (the same arguments otherwise)."""
    folder = tmp_path_factory.mktemp("bags")
    made = {}
    for fmt, name in (("mcap", "s.mcap"), ("db3", "s.db3"), ("bag1", "s.bag")):
        made[fmt] = folder / name
        assert invoke("synth", "--world", "lab", "--seed", "1", *FAST, "--format", fmt, "--output", str(made[fmt])) == 0
    return made


@pytest.mark.parametrize("fmt", ["mcap", "db3", "bag1"])
def test_bag_has_the_topics_types_and_rates(bags, fmt):
    path = bags[fmt]
    assert path.is_file() and not list(path.parent.glob(".*.part")), "one file, no leftovers"
    bag = read_bag(path)
    assert bag["_types"] == TYPES
    for topic, rate in RATES.items():
        times = np.array([t for t, _, _ in bag[topic]])
        assert len(times) == round(SECONDS * rate), topic
        assert times[0] == START_NS
        assert np.all(np.diff(times) == round(1e9 / rate)), topic
    assert len(bag["/tf_static"]) == 1 and len(bag["/mplog/truth"]) == 1
    for topic in ("/velodyne_points", "/ground_truth", "/joint_states"):
        assert all(stamp_ns(msg) == t for t, msg, _ in bag[topic]), f"{topic} header stamps match bag time"


@pytest.mark.parametrize("fmt", ["mcap", "db3", "bag1"])
def test_message_contents(bags, fmt):
    bag = read_bag(bags[fmt])
    _, cloud, _ = bag["/velodyne_points"][5]
    assert cloud.header.frame_id == "velodyne" and cloud.height == 1 and cloud.point_step == 22
    assert [(f.name, f.offset, f.datatype) for f in cloud.fields] == [
        ("x", 0, 7),
        ("y", 4, 7),
        ("z", 8, 7),
        ("intensity", 12, 7),
        ("ring", 16, 4),
        ("time", 18, 7),
    ]
    points = np.frombuffer(bytes(cloud.data), dtype=POINT_DTYPE)
    assert len(points) == cloud.width > 0.9 * 16 * 90
    assert set(np.unique(points["ring"])) == set(range(16))
    assert points["time"].min() >= 0.0 and points["time"].max() < 0.1
    _, odom, _ = bag["/ground_truth"][-1]
    assert odom.header.frame_id == "map" and odom.child_frame_id == "base_link"
    _, joints, _ = bag["/joint_states"][-1]
    assert list(joints.name) == list(WHEEL_JOINTS) and len(joints.velocity) == 4
    _, tf, _ = bag["/tf_static"][0]
    (lidar_tf,) = tf.transforms
    assert (lidar_tf.header.frame_id, lidar_tf.child_frame_id) == ("base_link", "velodyne")
    assert lidar_tf.transform.translation.z == pytest.approx(0.40)
    truth = json.loads(bag["/mplog/truth"][0][1].data)
    assert truth["format"] == "mplog.truth" and truth["seed"] == 1 and truth["driver"] == "teleop"
    assert World.from_dict(truth["world"]) == World.load("lab")
    assert Faults.from_dict(truth["faults"]).is_nominal and truth["mplog_version"]


def test_ground_truth_twist_and_wheel_angles_agree_with_the_motion(bags):
    bag = read_bag(bags["mcap"])
    odom = [m for _, m, _ in bag["/ground_truth"]]
    xy = np.array([[m.pose.pose.position.x, m.pose.pose.position.y] for m in odom])
    q = np.array(
        [
            [m.pose.pose.orientation.x, m.pose.pose.orientation.y, m.pose.pose.orientation.z, m.pose.pose.orientation.w]
            for m in odom
        ]
    )
    yaw = quaternion_to_yaw(q)
    vx = np.array([m.twist.twist.linear.x for m in odom])
    wz = np.array([m.twist.twist.angular.z for m in odom])
    dt = 1 / 50
    step = np.diff(xy, axis=0)
    forward = np.cos(yaw[:-1]) * step[:, 0] + np.sin(yaw[:-1]) * step[:, 1]
    assert np.allclose(forward / dt, 0.5 * (vx[:-1] + vx[1:]), atol=0.02)
    assert np.allclose(np.diff(np.unwrap(yaw)) / dt, 0.5 * (wz[:-1] + wz[1:]), atol=0.05)
    joints = [m for _, m, _ in bag["/joint_states"]]
    angle = np.array([m.position for m in joints])
    speed = np.array([m.velocity for m in joints])
    assert np.allclose(np.diff(angle, axis=0), 0.5 * (speed[:-1] + speed[1:]) * dt, atol=0.01)


def test_same_arguments_same_payloads_other_seed_other_commands(bags, tmp_path, capsys):
    again = tmp_path / "s.mcap"  # the name is in the bag's metadata
    other = tmp_path / "other.mcap"
    assert run_mplog(capsys, "synth", "--seed", "1", *FAST, "-o", str(again))[0] == 0
    assert run_mplog(capsys, "synth", "--seed", "2", *FAST, "-o", str(other))[0] == 0
    first, second, third = read_bag(bags["mcap"]), read_bag(again), read_bag(other)
    for topic in TYPES:
        assert [(t, raw) for t, _, raw in first[topic]] == [(t, raw) for t, _, raw in second[topic]], topic
    assert again.read_bytes() == bags["mcap"].read_bytes(), "byte for byte"
    cmd = [raw for _, _, raw in first["/cmd_vel"]]
    assert cmd != [raw for _, _, raw in third["/cmd_vel"]]


def test_command_script_is_replayed_and_stamped_twists(tmp_path, capsys):
    script = tmp_path / "straight.csv"
    script.write_text("t,v,w\n0,0.5,0\n1.0,0.5,0.4\n1.5,0,0\n")
    out = tmp_path / "scripted.db3"
    code, stdout, _ = run_mplog(
        capsys, "synth", "--commands", str(script), "--stamped", "--azimuth-step", "4", "-o", str(out)
    )
    assert code == 0 and stdout.count("\n") == 1 and "wrote" in stdout
    bag = read_bag(out)
    assert bag["_types"]["/cmd_vel"] == "geometry_msgs/msg/TwistStamped"
    cmds = bag["/cmd_vel"]
    assert len(cmds) == 30, "the script's last row ends the run"
    v = np.array([m.twist.linear.x for _, m, _ in cmds])
    w = np.array([m.twist.angular.z for _, m, _ in cmds])
    assert np.all(v[:20] == 0.5) and np.all(w[:20] == 0.0) and np.all(w[20:30] == 0.4)
    assert all(stamp_ns(m) == t and m.header.frame_id == "base_link" for t, m, _ in cmds)
    truth = json.loads(bag["/mplog/truth"][0][1].data)
    assert truth["driver"] == "commands" and truth["commands_source"] == str(script)
    odom = bag["/ground_truth"][-1][1]
    assert 0.5 < odom.pose.pose.position.x < 0.75, "about 1.5 s at up to 0.5 m/s"


def test_faults_are_recorded(tmp_path, capsys):
    out = tmp_path / "capped.mcap"
    code, _, _ = run_mplog(
        capsys,
        "synth",
        "--duration",
        "0.5",
        "--azimuth-step",
        "10",
        "--fault",
        "left_speed_cap=5",
        "-o",
        str(out),
    )
    assert code == 0
    truth = json.loads(read_bag(out)["/mplog/truth"][0][1].data)
    assert truth["faults"]["left_speed_cap"] == 5.0 and "left_speed_cap=5" in truth["faults_summary"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--world", "moon"], "unknown world 'moon'"),
        (["--fault", "left_speed_cap=fast"], "not a number"),
        (["--fault", "wobble=1"], "unknown fault 'wobble'"),
        (["--commands", "{bad_csv}"], "does not increase"),
        (["--commands", "{missing}"], "does not exist"),
        (["--format", "db3"], "does not end in .db3"),
        (["--format", "zip"], "unknown bag format"),
        (["--duration", "0.01"], "too short"),
        (["--azimuth-step", "0"], "azimuth step"),
        (["--seed", "-3"], "negative"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, message):
    bad_csv = tmp_path / "bad.csv"
    bad_csv.write_text("t,v,w\n0,0,0\n0,1,0\n")
    args = [a.format(bad_csv=bad_csv, missing=tmp_path / "none.csv") for a in args]
    out = tmp_path / "out.mcap"
    code, _, stderr = run_mplog(capsys, "synth", "--duration", "0.5", *args, "-o", str(out))
    assert code == 2
    assert message in stderr and stderr.count("\n") == 1 and "Traceback" not in stderr
    assert not out.exists() and not list(tmp_path.glob(".*.part"))


def test_builtin_square_script_reads():
    from mplog.io.commands_csv import read_commands_csv
    from mplog.resources import data_dir

    square = read_commands_csv(data_dir() / "commands" / "square.csv")
    assert square.t[-1] == pytest.approx(19.0) and set(np.unique(square.w)) == {-1.0, 0.0}


def test_demo_refuses_a_log_too_short_to_plan_with(tmp_path, capsys):
    code, _, stderr = run_mplog(capsys, "demo", "--duration", "0.5", "--output", str(tmp_path / "demo"))
    assert code == 2 and "too short" in stderr and len(stderr.strip().splitlines()) == 1
    assert not (tmp_path / "demo").exists()


def test_bench_synth_prints_the_split(capsys):
    code, stdout, _ = run_mplog(capsys, "bench", "synth", "--duration", "0.5", "--azimuth-step", "10")
    assert code == 0
    assert "x real time" in stdout and "ray casting" in stdout and "DART alone" in stdout


def test_output_that_is_a_folder_is_refused(tmp_path, capsys):
    folder = tmp_path / "taken.mcap"
    folder.mkdir()
    code, _, stderr = run_mplog(capsys, "synth", "--duration", "0.5", "-o", str(folder))
    assert code == 2 and "is a folder" in stderr
