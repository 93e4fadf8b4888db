"""The run's bag-like log: topics, time order, and ``extract`` reading it like any other log."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mplog.extraction import ExtractOptions, extract
from mplog.io.bag import open_bag
from mplog.robot import Robot
from mplog.sim.dart_robot import SkidSteerSim
from mplog.sim.run_log import EVENTS, LOCALIZATION, PLAN, RunLog
from mplog.sim.run_result import NavigationTask
from mplog.sim.synth import CMD_VEL, GROUND_TRUTH, JOINT_STATES, START_NS, TRUTH
from mplog.world import World


@pytest.fixture(scope="module")
def run_log(tmp_path_factory):
    """Two seconds of a gentle left arc in the open world, logged in 0.2 s stretches."""
    task = NavigationTask(World.load("open"), Robot.load("jackal"), goal=(3.0, 2.0), seed=4)
    sim = SkidSteerSim(task.robot, task.world)
    path = tmp_path_factory.mktemp("runlog") / "run.mcap"
    with RunLog(path, task.truth("mp", "ground-truth"), task.robot.lidar_extrinsic) as log:
        log.states(sim.record)
        log.plan(0.0, [0.0, 1.0, 2.0], [[0, 0, 0], [0.5, 0, 0], [1, 0, 0]])
        for k in range(10):
            t = sim.time
            log.command(t, 0.5, 0.3)
            log.localization(t, sim.pose)
            log.states(sim.step(0.5, 0.3, 0.2))
            log.event(t, {"kind": "vote", "cluster": k})
            log.flush()
    return path, log.counts


def test_topics_and_time_order(run_log) -> None:
    from mcap.reader import make_reader

    path, counts = run_log
    assert counts[CMD_VEL] == 10 and counts[LOCALIZATION] == 10 and counts[PLAN] == 1 and counts[EVENTS] == 10
    assert counts[GROUND_TRUTH] == counts[JOINT_STATES] == 101  # 0 .. 2 s at 50 Hz
    with path.open("rb") as stream:
        times = [m.log_time for _, _, m in make_reader(stream).iter_messages(log_time_order=False)]
    assert times == sorted(times) and times[0] == START_NS
    with open_bag(path) as bag:
        (_, _, truth), *_ = bag.messages([TRUTH])
        doc = json.loads(truth.data)
        assert doc["format"] == "mplog.truth" and doc["goal"] == [3.0, 2.0] and doc["seed"] == 4
        events = [json.loads(m.data) for _, _, m in bag.messages([EVENTS])]
        assert [e["cluster"] for e in events] == list(range(10))


def test_extract_reads_the_run_like_any_log(run_log) -> None:
    path, _ = run_log
    result = extract(path, ExtractOptions(pose_topic=GROUND_TRUTH))
    assert result.primitives is not None and len(result.primitives) == 2  # two whole 1 s windows
    first = result.primitives[0]
    np.testing.assert_allclose(first.commands, [[0.5, 0.3]] * 5, atol=1e-9)
    # It moved forward and turned left (a skid steer turns less than the command asks).
    x, y, yaw = first.end_pose
    assert 0.3 < x < 0.55 and y > 0 and 0.1 < yaw < 0.3


def test_mplog_extract_command_reads_the_run_log(run_log, tmp_path) -> None:
    from typer.testing import CliRunner

    from mplog.cli import app
    from mplog.primitives.primitive import load_primitives

    path, _ = run_log
    result = CliRunner().invoke(app, ["extract", str(path), "--pose-topic", GROUND_TRUTH, "-o", str(tmp_path / "x")])
    assert result.exit_code == 0, result.output
    primitives, _ = load_primitives(tmp_path / "x" / "primitives.json")
    assert len(primitives) == 2 and np.allclose(primitives[1].commands, [[0.5, 0.3]] * 5)
