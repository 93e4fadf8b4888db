"""Topics and time as real robots record them: header stamps that are zero, frozen or on another clock,
several command topics (a twist_mux), commands that stop without a final zero, planar lidars."""

from __future__ import annotations

import json

import numpy as np
import pytest
from bagtools import Message, arc, command_messages, scan_messages, stamp, write_bag

from mplog.errors import BagError
from mplog.extraction import ExtractOptions, extract
from mplog.io.bag import open_bag
from mplog.io.clock import choose_clocks, judge_stamps
from mplog.io.pointcloud import decode_laserscan
from mplog.io.topics import choose_command_topic
from mplog.timeseries import Commands

T0 = 100.0


@pytest.mark.parametrize(
    ("stamps", "clock", "reason"),
    [
        (T0 + 0.1 * np.arange(20), "header", "within"),
        (np.zeros(20), "receive", "every header stamp is zero"),
        (np.full(20, T0), "receive", "frozen"),
        (T0 + 0.1 * np.arange(20) - 3600.0, "receive", "another clock"),
        (np.r_[T0 + 0.1 * np.arange(10), np.zeros(10)], "receive", "10 of 20 header stamps are zero"),
    ],
)
def test_stamps_are_judged_against_receive_times(stamps, clock, reason):
    receive = T0 + 0.1 * np.arange(20) + 0.02  # 20 ms transport
    choice = judge_stamps(stamps, receive)
    assert choice.clock == clock and reason in choice.reason


def _moving_log(tmp_path, name, restamp=None, commands=None):
    """2 s driving straight at 0.3 m/s in the lab (scans at 10 Hz, commands at 20 Hz)."""
    scans = scan_messages(arc(0.3, 0.0, (0.5, 0.5, 0.0)), 2.0, t0=T0)
    for k, m in enumerate(scans):
        if restamp is not None:
            m.msg.header.stamp = stamp(restamp(k, m.t))
    cmds = commands if commands is not None else command_messages(0.3, 0.0, 2.0, t0=T0)
    return write_bag(tmp_path / name, sorted([*scans, *cmds], key=lambda m: m.t))


@pytest.mark.parametrize(
    ("restamp", "reason"),
    [
        (lambda k, t: T0, "frozen"),  # a driver that stamps once
        (lambda k, t: 0.0, "zero"),
        (lambda k, t: t - 1e6, "another clock"),  # the sensor's own clock
    ],
)
def test_bad_scan_stamps_fall_back_to_receive_times_and_are_recorded(tmp_path, restamp, reason):
    bag = _moving_log(tmp_path, "bad", restamp)
    result = extract(bag)
    clocks = result.summary["clocks"]
    assert clocks["/velodyne_points"]["clock"] == "receive" and reason in clocks["/velodyne_points"]["reason"]
    assert any(note.startswith("/velodyne_points:") and "receive" in note for note in result.notes)
    assert result.trajectory.duration == pytest.approx(1.9, abs=0.11)
    assert result.trajectory.path_length() == pytest.approx(0.3 * 1.9, abs=0.08)
    if reason != "frozen":
        forced = extract(bag, ExtractOptions(clock="header"))
        assert forced.summary["clocks"]["/velodyne_points"] == {"clock": "header", "reason": "as --clock asks"}
    else:
        with pytest.raises(BagError, match=r"header stamps look frozen \(try --clock receive\)"):
            extract(bag, ExtractOptions(clock="header"))


def _renamed(messages, topic, v=None, w=None):
    from bagtools import twist

    return [Message(topic, m.msgtype, m.t, m.msg if v is None else twist(v, w)) for m in messages]


def test_the_mux_output_drives_where_there_is_one(tmp_path):
    base = command_messages(0.3, 0.0, 2.0, t0=T0)
    cmds = [
        *_renamed(base, "/teleop/cmd_vel", 0.0, 0.0),
        *_renamed(base, "/nav/cmd_vel", 0.3, 0.0),
        *_renamed(base, "/cmd_vel_mux/output"),
    ]
    bag = write_bag(tmp_path / "mux", sorted(cmds, key=lambda m: m.t))
    with open_bag(bag) as b:
        choice = choose_command_topic(b)
    assert choice.topic.name == "/cmd_vel_mux/output" and "multiplexer" in choice.reason and not choice.by_motion
    assert set(choice.others) == {"/teleop/cmd_vel", "/nav/cmd_vel"}


def test_without_a_mux_output_the_commands_that_explain_the_motion_drive(tmp_path):
    base = command_messages(0.3, 0.0, 2.0, t0=T0)
    cmds = [*_renamed(base, "/teleop/cmd_vel", 0.0, 0.6), *_renamed(base, "/nav/cmd_vel")]
    bag = _moving_log(tmp_path, "two", commands=cmds)
    with open_bag(bag) as b:
        assert choose_command_topic(b).by_motion
    result = extract(bag)
    assert result.summary["topics"]["commands"]["name"] == "/nav/cmd_vel"
    assert "best explain the motion" in result.summary["commands"]["chosen_because"]
    assert any("also possible: /teleop/cmd_vel" in note for note in result.notes)
    named = extract(bag, ExtractOptions(cmd_topic="/teleop/cmd_vel"))
    assert named.summary["topics"]["commands"]["name"] == "/teleop/cmd_vel"


def test_commands_that_stop_without_a_final_zero_stop_after_the_timeout():
    c = Commands(np.array([0.0, 0.1, 0.2, 2.0, 2.05]), np.array([0.3, 0.3, 0.3, 0.2, 0.0]), np.zeros(5))
    timed, added = c.with_timeout(0.5, end=5.0)
    assert added == 1  # after 0.2 s; the final 0 needs none
    assert np.allclose(timed.at(np.array([0.65, 0.75, 2.01, 3.0]))[:, 0], [0.3, 0.0, 0.2, 0.0])
    last, added = Commands(np.array([0.0]), np.array([0.5]), np.array([0.1])).with_timeout(0.5, end=0.3)
    assert added == 0 and len(last) == 1, "the log ends before the timeout: nothing is added"


def test_an_irregular_command_stream_that_stops_is_noted(tmp_path):
    rng = np.random.default_rng(0)
    times = np.sort(T0 + rng.uniform(0.0, 1.0, 15))  # bursts for 1 s, then silence while the scans go on
    cmds = command_messages(0.3, 0.0, 1.0, t0=T0)[:15]
    cmds = [Message(m.topic, m.msgtype, float(t), m.msg) for m, t in zip(cmds, times, strict=True)]
    result = extract(_moving_log(tmp_path, "stops", commands=cmds))
    assert result.summary["commands"]["stops_added"] == 1
    assert any("1 stop added where the commands fell silent" in note for note in result.notes)
    assert result.summary["commands"]["timing"]["timing"] == "timeout"
    assert result.commands.at(np.array([times[-1] + 0.6]))[0, 0] == 0.0


def test_a_planar_laserscan_becomes_points_with_times(realdata):
    with open_bag(realdata / "embag_luminar" / "test.bag") as bag:
        _, t, msg = next(bag.messages(["/base_scan"]))
    scan = decode_laserscan(msg, t * 1e-9)
    ranges = np.asarray(msg.ranges)
    valid = np.isfinite(ranges) & (ranges >= msg.range_min) & (ranges <= msg.range_max)
    assert len(scan) == int(valid.sum()) > 50 and np.all(scan.points[:, 2] == 0.0)
    assert np.allclose(np.hypot(scan.points[:, 0], scan.points[:, 1]), ranges[valid], atol=1e-5)
    if msg.time_increment > 0:
        assert scan.times is not None and scan.times.max() <= len(ranges) * msg.time_increment


def test_real_luminar_bag_has_stamps_on_another_clock(realdata):
    with open_bag(realdata / "embag_luminar" / "test.bag") as bag:
        clocks = choose_clocks(bag, [bag.topics["/luminar_pointcloud"], bag.topics["/base_scan"]], "auto")
    assert clocks["/luminar_pointcloud"].clock == "receive" and "another clock" in clocks["/luminar_pointcloud"].reason


def test_info_shows_the_clock_decisions_and_the_reading_notes(tmp_path, mplog):
    bag = _moving_log(tmp_path, "frozen", lambda k, t: T0)
    code, out, _ = mplog("info", bag, "--json", "--clock", "auto")
    assert code == 0
    doc = json.loads(out)
    assert doc["extract_would_use"]["clocks"]["/velodyne_points"]["clock"] == "receive"
    code, out, _ = mplog("info", bag)
    assert "clock of /velodyne_points: receive (header stamps frozen" in " ".join(out.split())


@pytest.mark.parametrize("command", ["extract", "info", "report"])
def test_every_bag_reading_command_takes_the_same_input_options(command, mplog):
    code, out, _ = mplog(command, "--help")
    assert code == 0
    for option in ("--scan-topic", "--cmd-topic", "--pose-topic", "--clock", "--extrinsic", "--base-frame", "--robot"):
        assert option in out, (command, option)
