"""Commands as real bases take them, on small generated bags of a robot driven by key presses (one message a press,
as keyboard teleop sends them) with 5 Hz wheel odometry: a base that holds each command, one that times out, poses
with lost messages and a real gap, a log with odometry but no commands, and a robot capped below its commands."""

from __future__ import annotations

import json

import numpy as np
import pytest
from bagtools import Message, odometry, twist, write_bag

from mplog.command_timing import decide_command_timing
from mplog.extraction import ExtractOptions, extract
from mplog.primitives.library import Library
from mplog.timeseries import Commands, Trajectory

T0 = 100.0
PRESSES = [(0.5, 0.3, 0.0), (3.0, 0.0, 0.8), (5.5, -0.2, 0.0), (8.0, 0.25, 0.5), (10.5, 0.0, 0.0)]
"""(time, v, w) of each key press: forward, a turn on the spot, reverse, an arc, stop."""
END = 12.0
TIMEOUT = 0.5


def _drive(hold: bool, step: float = 0.01, cap: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """The robot's poses (N, 3) at times (N,) under the presses: each held to the next (``hold``) or stopped 0.5 s
    after it, reached through a 0.1 s first-order lag, its forward speed held to ``cap``."""
    t = np.arange(0.0, END, step)
    poses = np.zeros((len(t), 3))
    v = w = 0.0
    for i in range(1, len(t)):
        done = [p for p in PRESSES if p[0] <= t[i]]
        target = (0.0, 0.0) if not done else done[-1][1:]
        if done and not hold and t[i] - done[-1][0] > TIMEOUT:
            target = (0.0, 0.0)
        v += (float(np.clip(target[0], -cap, cap)) - v) * step / 0.1
        w += (target[1] - w) * step / 0.1
        x, y, yaw = poses[i - 1]
        poses[i] = x + v * np.cos(yaw) * step, y + v * np.sin(yaw) * step, yaw + w * step
    return t, poses


def _odometry_times(rng: np.random.Generator, lost: tuple[int, ...] = (), gap: tuple[float, float] | None = None):
    """5 Hz with 30 ms of jitter, some messages lost, and optionally a stretch without any."""
    t = np.arange(0.0, END - 0.1, 0.2) + rng.uniform(-0.03, 0.03, int(np.ceil((END - 0.1) / 0.2)))
    keep = ~np.isin(np.arange(len(t)), lost)
    if gap is not None:
        keep &= (t < gap[0]) | (t > gap[1])
    return np.sort(np.clip(t[keep], 0.0, None))


def _log(tmp_path, name: str, hold: bool = True, commands: bool = True, cap: float = np.inf, **odometry_times):
    truth_t, truth = _drive(hold, cap=cap)
    odom_t = _odometry_times(np.random.default_rng(7), **odometry_times)
    poses = np.stack([np.interp(odom_t, truth_t, truth[:, k]) for k in range(3)], axis=1)
    speed = np.gradient(poses[:, 0], odom_t) * np.cos(poses[:, 2]) + np.gradient(poses[:, 1], odom_t) * np.sin(
        poses[:, 2]
    )
    messages = [
        Message("/odom", "nav_msgs/msg/Odometry", T0 + t, odometry(T0 + t, *p, v=s, w=0.0))
        for t, p, s in zip(odom_t, poses, speed, strict=True)
    ]
    if commands:
        messages += [Message("/cmd_vel", "geometry_msgs/msg/Twist", T0 + t, twist(v, w)) for t, v, w in PRESSES]
    return write_bag(tmp_path / name, sorted(messages, key=lambda m: m.t))


def test_a_base_that_holds_each_key_press_is_read_as_holding_it(tmp_path):
    result = extract(_log(tmp_path, "held"), ExtractOptions(pose_topic="/odom"))
    timing = result.summary["commands"]["timing"]
    assert timing["timing"] == "held" and timing["held"] == 4 and timing["stopped"] == 0
    assert [e["verdict"] for e in timing["evidence"]] == ["held"] * 4
    assert all(e["motion_after"] > 0.8 for e in timing["evidence"]), "it kept moving as commanded"
    assert timing["stops_added"] == 0 and any("holds its last command" in n for n in result.notes)
    mp = result.summary["primitives"]
    assert mp["moving_seconds"] == pytest.approx(10.0, abs=0.05) and mp["count"] == 10 and mp["dropped"] == {}
    assert mp["per_10_seconds_moving"] >= 2.0
    turning = [p for p in result.primitives if abs(p.commands[:, 1].mean() - 0.8) < 1e-9]
    assert turning and all(abs(p.path[-1, 2] - 0.8) < 0.1 for p in turning[1:]), "a turn on the spot, held 2.5 s"


def test_a_base_that_times_out_is_read_as_stopping(tmp_path):
    result = extract(_log(tmp_path, "timed-out", hold=False), ExtractOptions(pose_topic="/odom"))
    timing = result.summary["commands"]["timing"]
    assert timing["timing"] == "timeout" and timing["stopped"] == 4 and timing["held"] == 0
    assert all(e["motion_after"] < 0.1 for e in timing["evidence"]), "it came to rest after the timeout"
    assert timing["stops_added"] == 4
    executed = result.commands
    assert executed.at(np.array([T0 + 1.2]))[0, 0] == 0.0 and executed.at(np.array([T0 + 0.9]))[0, 0] == 0.3
    # Every press moved it for 0.5 s: no whole 1 s window of commanded motion, so no primitive is invented.
    assert result.summary["primitives"]["moving_seconds"] == pytest.approx(4 * TIMEOUT, abs=0.01)
    assert result.primitives == []


def test_without_silences_long_enough_to_tell_the_timeout_is_assumed_and_said():
    t = np.arange(0.0, 3.0, 0.1)
    commands = Commands(t, np.full(t.size, 0.2), np.zeros(t.size))
    timing = decide_command_timing(commands, Trajectory(t, np.c_[0.2 * t, 0 * t, 0 * t]))
    assert timing.timing == "timeout" and timing.reason.startswith("assumed") and not timing.silences
    assert timing.to_dict()["evidence"] == []


def test_5_hz_odometry_with_lost_messages_is_interpolated_and_only_a_real_gap_drops_windows(tmp_path):
    lossy = extract(_log(tmp_path, "lossy", lost=(9, 10, 11, 30, 41)), ExtractOptions(pose_topic="/odom"))
    assert lossy.summary["primitives"]["dropped"] == {} and lossy.summary["primitives"]["count"] == 10
    assert lossy.summary["primitives"]["pose_gap_limit"] == pytest.approx(1.0)
    gappy = extract(_log(tmp_path, "gap", gap=(4.0, 6.0)), ExtractOptions(pose_topic="/odom"))
    mp = gappy.summary["primitives"]
    assert mp["dropped"] == {"pose_gap": 3} and mp["count"] == 7, "the windows over the 2 s without odometry go"


def test_a_log_with_odometry_and_no_commands_says_what_it_can_and_cannot(tmp_path, mplog):
    bag = _log(tmp_path, "odometry-only", commands=False)
    result = extract(bag, ExtractOptions(pose_topic="/odom"))
    assert result.commands is None and result.primitives is None
    limits = result.summary["limits"]
    assert limits["linear"]["commanded"] is None and limits["linear"]["reached"] == pytest.approx(0.3, abs=0.02)
    assert any("no degradation can be judged" in note for note in result.notes)
    out = tmp_path / "report"
    code, stdout, stderr = mplog("report", bag, "--pose-topic", "/odom", "--output", out)
    assert code == 0, stderr
    assert "Not judged: it has no velocity commands" in stdout and "ROBOT ASSUMED" in stderr
    doc = json.loads((out / "report.json").read_text())
    assert doc["verdict"]["status"] == "not judged" and doc["robot"]["assumed"]
    assert {u["kind"] for u in doc["verdict"]["inconclusive"]} >= {"speed_cap", "radius_ratio", "speed_gain"}
    text = (out / "report.md").read_text()
    assert "No degradation found" not in text and "What it cannot tell without commands" in text
    # Its odometry's own twist named as the commands is no better: still not judged.
    code, stdout, _ = mplog(
        "report", bag, "--pose-topic", "/odom", "--cmd-topic", "/odom", "--robot", "neato", "--output", tmp_path / "r2"
    )
    assert code == 0 and "Not judged: its only commands are its odometry's own measured twist" in stdout


def test_a_cap_the_log_shows_becomes_the_robots_limit_in_planning_and_simulation(tmp_path):
    from mplog.extraction import adopt_robot, learn_library, write_outputs
    from mplog.robot import Robot
    from mplog.sim.dart_robot import SkidSteerSim

    result = extract(_log(tmp_path, "capped", cap=0.2), ExtractOptions(pose_topic="/odom"))
    linear = result.summary["limits"]["linear"]
    assert linear["capped"] and linear["commanded"] == 0.3 and linear["reached"] == pytest.approx(0.2, abs=0.01)
    assert not result.summary["limits"]["angular"]["capped"], "it turned as commanded"
    robot = adopt_robot(result, Robot.load("neato"))
    assert robot.max_linear_speed == pytest.approx(0.2, abs=0.01) and result.summary["robot"]["limits_from_log"]
    assert any("caps the robot below its description" in note for note in result.notes)
    out = tmp_path / "out"
    write_outputs(result, out, learn_library(result, out, robot=robot), robot)
    written = Robot.load(out / "robot.toml")
    assert written == robot and Library.load(out / "library.json").robot == robot
    sim = SkidSteerSim(written)
    sim.step(0.3, 0.0, 3.0)
    assert sim.pose[0] < 3.0 * robot.max_linear_speed + 1e-3, "the simulated robot keeps to the learned cap"
