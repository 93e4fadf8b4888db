"""Faults that change during a run: parsing (CLI and TOML), the values in force over time, the simulator
applying them, the logs recording them, and the one-line refusals."""

import json

import numpy as np
import pytest
from adapt_helpers import observed_library
from mplog_cli import invoke
from rosbags.highlevel import AnyReader

from mplog.adapt.navigate import run_adaptive
from mplog.cli.options import faults_from_options
from mplog.errors import ConfigError
from mplog.robot import Robot
from mplog.sim.dart_robot import SkidSteerSim
from mplog.sim.faults import Faults, FaultSchedule
from mplog.sim.run_result import NavigationTask, RunResult
from mplog.world import World

TOP = 20.0
"""A top wheel speed for ``Faults.at`` (what 'no cap' ramps from)."""


def test_cli_forms_start_ramp_and_end():
    f = Faults.parse(["left_speed_cap=5@12", "payload_kg=10@2+4..30", "payload_offset=0 0 0.1@1"])
    cap, payload, offset = sorted(f.schedule, key=lambda s: s.name)
    assert (cap.name, cap.value, cap.start, cap.ramp, cap.end) == ("left_speed_cap", 5.0, 12.0, 0.0, None)
    assert (payload.value, payload.start, payload.ramp, payload.end) == (10.0, 2.0, 4.0, 30.0)
    assert offset.value == (0.0, 0.0, 0.1)
    assert f.left_speed_cap is None and f.payload_kg == 0.0, "outside the schedules the robot is as given"
    assert f.describe() == (
        "left_speed_cap=5 rad/s from 12 s, payload_kg=10 from 2 s (ramp 4 s) to 30 s, "
        "payload_offset=(0, 0, 0.1) m from 1 s"
    )


def test_values_in_force_step_ramp_and_end():
    f = Faults.parse(["left_speed_cap=7", "left_speed_cap=5@12", "torque_scale=0.5@10+4..20", "right_speed_cap=4@3+2"])
    assert f.at(11.99, TOP).left_speed_cap == 7.0 and f.at(12.0, TOP).left_speed_cap == 5.0
    assert f.at(9.0, TOP).torque_scale == 1.0
    assert f.at(11.0, TOP).torque_scale == pytest.approx(0.875)
    assert f.at(15.0, TOP).torque_scale == 0.5 and f.at(20.0, TOP).torque_scale == 1.0, "back at the end"
    # A cap ramping in from none starts from the robot's top speed.
    assert f.at(4.0, TOP).right_speed_cap == pytest.approx(12.0) and f.at(6.0, TOP).right_speed_cap == 4.0
    assert f.at(4.0, TOP).schedule == () and Faults().at(4.0, TOP) == Faults()
    assert f.change_times(1.0) == [3.0, 4.0, 5.0, 10.0, 11.0, 12.0, 13.0, 14.0, 20.0]


def test_toml_schedule_tables_and_the_command_line_over_them(tmp_path):
    path = tmp_path / "faults.toml"
    path.write_text(
        "payload_kg = 5.0\n"
        '[[schedule]]\nname = "left_speed_cap"\nvalue = 5.0\nstart = 12.0\nramp = 2.0\nend = 15.0\n'
        '[[schedule]]\nname = "left_speed_cap"\nvalue = "none"\nstart = 15.0\nend = 18.0\n'
        '[[schedule]]\nname = "wheel_radius_scale_fl"\nvalue = 0.9\nstart = 4.0\n'
    )
    f = Faults.load(path)
    assert f.payload_kg == 5.0 and len(f.schedule) == 3
    assert f.schedule[0] == FaultSchedule("left_speed_cap", 5.0, 12.0, 2.0, 15.0)
    assert f.schedule[1].value is None
    # A schedule of a name on the command line replaces the file's of that name; the others stay.
    g = faults_from_options(path, ["left_speed_cap=4@20"])
    assert [(s.name, s.value, s.start) for s in g.schedule] == [
        ("left_speed_cap", 4.0, 20.0),
        ("wheel_radius_scale_fl", 0.9, 4.0),
    ]
    assert Faults.from_dict(json.loads(json.dumps(f.to_dict()))) == f
    assert "schedule" not in Faults(payload_kg=3.0).to_dict(), "a fault set without one reads as before"


@pytest.mark.parametrize(
    ("specs", "message"),
    [
        (["left_speed_cap=5@12", "left_speed_cap=4@14"], "schedules of left_speed_cap overlap: the one from 12 s runs"),
        (["bogus=5@12"], "unknown fault 'bogus' in a schedule: valid names are left_speed_cap"),
        (["left_speed_cap=5@"], "give VALUE@START[+RAMP][..END]"),
        (["left_speed_cap=5@3+"], "give VALUE@START[+RAMP][..END]"),
        (["left_speed_cap=5@soon"], "left_speed_cap start: 'soon' is not a number"),
        (["left_speed_cap=5@-1"], "start -1 s is negative"),
        (["left_speed_cap=5@3+-1"], "ramp -1 s is negative"),
        (["left_speed_cap=5@3+2..4"], "end 4 s must come after the start plus the ramp (5 s)"),
        (["left_speed_cap=-5@3"], "must be greater than 0"),
        (["wheel_radius_scale_fl=0.1@3"], "outside 0.5..1.5"),
    ],
)
def test_bad_schedules_are_one_line_config_errors(specs, message):
    with pytest.raises(ConfigError) as info:
        Faults.parse(specs)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_overlap_from_the_file_and_bad_tables(tmp_path):
    path = tmp_path / "f.toml"
    path.write_text(
        '[[schedule]]\nname = "friction"\nvalue = 0.3\nstart = 2.0\nend = 9.0\n'
        '[[schedule]]\nname = "friction"\nvalue = 0.2\nstart = 8.0\n'
    )
    with pytest.raises(ConfigError, match=r"f.toml: fault schedules of friction overlap: .* runs to 9 s"):
        Faults.load(path)
    with pytest.raises(ConfigError, match="unknown key 'begin'"):
        Faults.from_dict({"schedule": [{"name": "friction", "value": 0.3, "begin": 2.0}]})
    with pytest.raises(ConfigError, match="no 'start'"):
        Faults.from_dict({"schedule": [{"name": "friction", "value": 0.3}]})
    # One after the other is no overlap.
    ok = Faults.parse(["friction=0.3@2..8", "friction=0.2@8"])
    assert ok.at(7.9, TOP).friction == 0.3 and ok.at(8.0, TOP).friction == 0.2


def test_the_simulator_applies_each_value_from_its_start():
    robot = Robot.load()
    sim = SkidSteerSim(
        robot, None, Faults.parse(["left_speed_cap=5@2", "wheel_radius_scale_fl=0.8@2", "wheel_radius_scale_rl=0.8@2"])
    )
    sim.step(0.8, 0.0, 4.0)
    rec = sim.record
    before, after = np.searchsorted(rec.t, 1.9), np.searchsorted(rec.t, 3.5)
    assert rec.wheel_actual[before, 0] > 8.0 and rec.wheel_actual[after, [0, 2]] == pytest.approx([5.0, 5.0], abs=0.01)
    assert rec.pose_se3[after, 2, 3] < rec.pose_se3[before, 2, 3] - 0.005, "the smaller tyre lowers the chassis"
    assert abs(rec.poses[before, 2]) < 1e-3 and rec.poses[after, 2] > 0.3, "capped left: it veers left"
    # A reset starts the run again from the values at t = 0: the same inputs give the same motion.
    sim.reset()
    sim.step(0.8, 0.0, 4.0)
    assert np.allclose(sim.record.poses, rec.poses, atol=1e-9)


def test_a_ramp_moves_the_cap_down_step_by_step():
    sim = SkidSteerSim(Robot.load(), None, Faults.parse(["left_speed_cap=2@1+2"]))
    sim.step(0.8, 0.0, 4.0)
    rec = sim.record
    top = Robot.load().max_wheel_speed
    for t in (2.0, 2.5):
        i = np.searchsorted(rec.t, t)
        expected = top + (t - 1.0) / 2.0 * (2.0 - top)
        assert rec.wheel_actual[i, 0] == pytest.approx(min(expected, 8.16), abs=0.1)


def test_synth_records_the_schedule_and_refuses_one_after_the_end(tmp_path, capsys):
    out = tmp_path / "s.mcap"
    args = ["synth", "--duration", "2", "--azimuth-step", "8", "--fault", "left_speed_cap=5@1+0.5"]
    assert invoke(*args, "-o", out) == 0
    with AnyReader([out]) as reader:
        (conn,) = [c for c in reader.connections if c.topic == "/mplog/truth"]
        (_, _, raw), *_ = reader.messages(connections=[conn])
        truth = json.loads(reader.deserialize(raw, conn.msgtype).data)
    assert truth["faults"]["schedule"] == [
        {"name": "left_speed_cap", "value": 5.0, "start": 1.0, "ramp": 0.5, "end": None}
    ]
    assert truth["faults_summary"] == "left_speed_cap=5 rad/s from 1 s (ramp 0.5 s)"
    capsys.readouterr()
    for bad, message in (
        (["--fault", "left_speed_cap=5@2"], "fault schedule left_speed_cap starts at 2 s, after the log ends (2 s)"),
        (["--fault", "speed_cap=5@1"], "unknown fault 'speed_cap' in a schedule"),
        (["--fault", "left_speed_cap=5@0.5", "--fault", "left_speed_cap=4@1"], "overlap"),
    ):
        refused = tmp_path / "refused.mcap"
        assert invoke("synth", "--duration", "2", *bad, "-o", refused) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1 and err.startswith("mplog: error: "), err
        assert not refused.exists() and not list(tmp_path.glob(".*")), "nothing written"


def test_navigation_takes_a_schedule_and_refuses_one_after_its_time_limit(tmp_path):
    world, library = World.load("open"), observed_library()
    late = Faults.parse(["right_speed_cap=4@16"])
    with pytest.raises(ConfigError, match="starts at 16 s, after the run's time limit ends \\(15 s\\)"):
        NavigationTask(world, library.robot, goal=(2.5, 1.0), faults=late, time_limit=15.0)
    faults = Faults.parse(["right_speed_cap=4@3"])
    task = NavigationTask(world, library.robot, goal=(2.5, 1.0), faults=faults, time_limit=15.0)
    run = run_adaptive(task, library)
    assert run.faults == faults and "from 3 s" in run.describe()
    assert RunResult.load(run.save(tmp_path / "run.json")).faults == faults
    assert task.truth("mp", "ground-truth")["faults"]["schedule"][0]["start"] == 3.0
    # The cap bites only from 3 s: before it both sides reach the same speeds as a healthy run's.
    healthy = run_adaptive(NavigationTask(world, library.robot, goal=(2.5, 1.0), time_limit=15.0), observed_library())
    early = run.wheels.t < 2.9
    assert np.allclose(run.wheels.actual[early], healthy.wheels.actual[: early.sum()], atol=1e-9)
    assert np.abs(run.wheels.actual[run.wheels.t >= 3.05][:, [1, 3]]).max() <= 4.0 + 1e-6
