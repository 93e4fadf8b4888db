import math

import numpy as np
import pytest

from mplog.errors import InputError
from mplog.io.commands_csv import read_commands_csv, write_commands_csv
from mplog.robot import Robot
from mplog.sim.teleop import ScriptedCommands, ScriptedTeleop, _ClearanceMap
from mplog.timeseries import Commands
from mplog.world import World

DT = 0.05


def drive_unicycle(driver, seconds, start=(0.0, 0.0, 0.0), yaw_scale=0.76):
    """A stand-in plant that turns less than commanded, as a skid steer does: commands and poses per tick."""
    x, y, yaw = start
    commands, poses = [], []
    for k in range(round(seconds / DT)):
        v, w = driver.command(k * DT, (x, y, yaw))
        commands.append((v, w))
        poses.append((x, y, yaw))
        x += v * math.cos(yaw) * DT
        y += v * math.sin(yaw) * DT
        yaw += yaw_scale * w * DT
    return np.array(commands), np.array(poses)


def test_teleop_is_seeded():
    lab, jackal = World.load("lab"), Robot.load()
    a, _ = drive_unicycle(ScriptedTeleop(lab, jackal, seed=3), 20)
    b, _ = drive_unicycle(ScriptedTeleop(lab, jackal, seed=3), 20)
    c, _ = drive_unicycle(ScriptedTeleop(lab, jackal, seed=4), 20)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_teleop_drives_like_a_person_and_keeps_clear():
    lab, jackal = World.load("lab"), Robot.load()
    teleop = ScriptedTeleop(lab, jackal, seed=0)
    cmd, poses = drive_unicycle(teleop, 200)
    v, w = cmd[:, 0], cmd[:, 1]
    clearance = _ClearanceMap(lab).at(poses[:, :2])
    assert clearance.min() > jackal.footprint_radius + 0.1
    moving = (np.abs(v) > 0.05) | (np.abs(w) > 0.1)
    assert moving.mean() > 0.75, "mostly moving, as the paper's teleop logs"
    assert np.any((v > 0.6) & (np.abs(w) < 0.15)), "fast forward runs"
    assert np.any((v > 0.1) & (v < 0.4) & (np.abs(w) < 0.15)), "slow forward runs"
    assert np.any((v > 0.15) & (w > 0.3)) and np.any((v > 0.15) & (w < -0.3)), "arcs both ways"
    assert np.any((np.abs(v) < 0.02) & (w > 0.4)) and np.any((np.abs(v) < 0.02) & (w < -0.4)), "turns in place"
    assert np.any((np.abs(v) < 0.005) & (np.abs(w) < 0.005)), "stops"
    assert np.all(np.abs(np.diff(v)) <= 1.5 * DT + 1e-9) and np.all(np.abs(np.diff(w)) <= 3.0 * DT + 1e-9)


def test_teleop_turns_away_from_a_wall_ahead():
    room = World.from_dict({"name": "room", "room": {"size": [4.0, 4.0]}})
    _, poses = drive_unicycle(ScriptedTeleop(room, Robot.load(), seed=1), 30, start=(1.0, 0.0, 0.0))
    assert np.max(np.abs(poses[:, :2])) < 2.0 - Robot.load().footprint_radius


def test_scripted_commands_hold_each_row():
    driver = ScriptedCommands(Commands(np.array([0.0, 1.0]), np.array([0.5, 0.0]), np.array([0.0, 1.0])))
    assert driver.command(0.0, (9, 9, 9)) == (0.5, 0.0)
    assert driver.command(0.99, (0, 0, 0)) == (0.5, 0.0)
    assert driver.command(5.0, (0, 0, 0)) == (0.0, 1.0)


def test_command_csv_round_trip(tmp_path):
    cmds = Commands(np.array([0.0, 0.5, 2.25]), np.array([0.5, -0.25, 0.0]), np.array([0.0, 1.0, -0.5]))
    path = write_commands_csv(tmp_path / "c.csv", cmds)
    assert path.read_text().splitlines()[0] == "t,v,w"
    back = read_commands_csv(path)
    assert np.allclose(back.t, cmds.t) and np.allclose(back.v, cmds.v) and np.allclose(back.w, cmds.w)
    (tmp_path / "commented.csv").write_text("# a square\nt, v, w\n\n0, 0.5, 0\n# turn\n2,0,1.57\n")
    assert len(read_commands_csv(tmp_path / "commented.csv")) == 2


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("time,v,w\n0,0,0\n", "expected the header"),
        ("t,v,w\n", "no commands"),
        ("t,v,w\n0,0.5\n", "three values"),
        ("t,v,w\n0,fast,0\n", "not three numbers"),
        ("t,v,w\n0,nan,0\n", "finite"),
        ("t,v,w\n-1,0,0\n", "negative"),
        ("t,v,w\n0,0,0\n1,0,0\n1,0,0\n", ":4: time 1 s does not increase"),
    ],
)
def test_bad_command_files_are_one_line_errors(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(InputError, match=message) as err:
        read_commands_csv(path)
    assert "\n" not in str(err.value)


def test_missing_command_file(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_commands_csv(tmp_path / "none.csv")


def test_teleop_keeps_the_simulated_robot_clear_of_obstacles():
    from mplog.sim.dart_robot import SkidSteerSim

    lab, jackal = World.load("lab"), Robot.load()
    sim = SkidSteerSim(jackal, lab)
    teleop = ScriptedTeleop(lab, jackal, seed=5)
    for k in range(round(60 / DT)):
        sim.step(*teleop.command(k * DT, sim.pose), DT)
    record = sim.record
    assert not record.collided
    assert _ClearanceMap(lab).at(record.poses[:, :2]).min() > jackal.footprint_radius + 0.1
    assert record.to_trajectory().path_length() > 10.0
