"""Adaptive navigation end to end: a short run under a fault, its result, its log read back by extract, the CLI."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from adapt_helpers import observed_library
from typer.testing import CliRunner

from mplog.adapt.navigate import run_adaptive
from mplog.cli import app, main
from mplog.errors import PlanningError
from mplog.extraction import ExtractOptions, extract
from mplog.localization import NoisyGroundTruth
from mplog.primitives.library import Library
from mplog.sim.faults import Faults
from mplog.sim.rest import STOP_TIME
from mplog.sim.run_result import NavigationTask, RunResult
from mplog.world import World

GOAL = (2.5, 1.0)


@pytest.fixture(scope="module")
def world() -> World:
    return World.load("open")


@pytest.fixture(scope="module")
def capped_run(world, tmp_path_factory):
    """Right wheels capped at 4 rad/s: the faster primitives veer right."""
    library = observed_library()
    log = tmp_path_factory.mktemp("nav") / "run.mcap"
    task = NavigationTask(world, library.robot, goal=GOAL, faults=Faults(right_speed_cap=4.0), time_limit=15.0)
    return run_adaptive(task, library, log=log), library, log


def test_reaches_the_goal_under_a_fault_by_adapting(capped_run) -> None:
    run, library, _ = capped_run
    assert run.success and run.end_reason == "goal reached" and run.run_time <= 15.0 + STOP_TIME
    a = run.details["adaptation"]
    assert a["downvotes"] >= 1 and a["candidates_born"] and a["candidates_promoted"] and a["clusters_disabled"]
    assert a["upvotes"] + a["downvotes"] == len([s for s in run.details["steps"] if "case" in s])
    # The library was adapted in place: the candidates are in it, promoted ones enabled, disabled ones off.
    for cid in a["candidates_promoted"]:
        assert library.cluster(cid).enabled and not library.cluster(cid).candidate
    for cid in a["clusters_disabled"]:
        assert not library.cluster(cid).enabled
    assert library.provenance["history"][-1]["action"] == "navigate"
    assert a["clusters_after"] == len(library) > a["clusters_before"]
    # Replanning happened after every primitive, each from where the robot had got to.
    assert a["plans"] == len(run.details["steps"])
    for step, plan in zip(run.details["steps"], run.details["plans"], strict=True):
        np.testing.assert_allclose(plan["poses"][0], step["start"])


def test_result_round_trip(capped_run, tmp_path) -> None:
    run, _, _ = capped_run
    back = RunResult.load(run.save(tmp_path / "run.json"))
    assert back.success and back.planner == "mp" and back.faults == run.faults
    assert back.details["adaptation"] == json.loads(json.dumps(run.details["adaptation"]))
    assert len(back.commands) == len(run.commands) and back.wheels.actual.shape == run.wheels.actual.shape


def test_extract_reads_the_run_log_like_any_log(capped_run) -> None:
    run, _, log = capped_run
    result = extract(log, ExtractOptions(pose_topic="/ground_truth"))
    assert result.primitives is not None and len(result.primitives) >= 3
    np.testing.assert_allclose(result.trajectory.poses[-1, :2], run.end_point[:2], atol=0.02)
    # The commands the log carries are the ones the navigator sent, in order.
    np.testing.assert_allclose(result.commands.v, run.commands.v)
    np.testing.assert_allclose(result.commands.w, run.commands.w)


def test_healthy_run_confirms_its_primitives(world) -> None:
    library = observed_library()
    run = run_adaptive(NavigationTask(world, library.robot, goal=GOAL), library)
    a = run.details["adaptation"]
    assert run.success and a["downvotes"] == 0 and not a["candidates_born"] and not a["clusters_disabled"]


def test_time_limit_and_noisy_localization_are_deterministic(world) -> None:
    def once() -> RunResult:
        library = observed_library()
        task = NavigationTask(world, library.robot, goal=(6.0, 0.0), time_limit=2.0, seed=3)
        return run_adaptive(task, library, localizer=NoisyGroundTruth(0.02, 0.01, np.random.default_rng(3)))

    a, b = once(), once()
    assert a.end_reason == "time limit" and not a.success and a.run_time <= 2.0 + STOP_TIME + 1e-9
    assert a.localization == "ground-truth+noise" and a.estimate is not None
    np.testing.assert_array_equal(a.trajectory.poses, b.trajectory.poses)
    np.testing.assert_array_equal(a.estimate.poses, b.estimate.poses)
    assert not np.allclose(a.estimate.poses[1:, :2], a.trajectory.interpolate(a.estimate.t[1:])[:, :2], atol=1e-4)


def test_a_goal_that_cannot_be_planned_is_a_user_error(world) -> None:
    library = observed_library()
    with pytest.raises(PlanningError, match="inside an obstacle"):
        run_adaptive(NavigationTask(world, library.robot, goal=(4.0, 3.0)), library)


def test_cli_navigate_saves_result_library_and_plot(tmp_path, monkeypatch, capsys) -> None:
    lib = observed_library().save(tmp_path / "lib.json")
    out, png, learned = tmp_path / "run.json", tmp_path / "run.png", tmp_path / "learned.json"
    args = ["navigate", "--library", str(lib), "--world", "open", "--goal", "2.5", "1", "--fault", "right_speed_cap=4",
            "--time-limit", "15", "--output", str(out), "--plot", str(png), "--save-library", str(learned)]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith("mp: reached (2.5, 1)") and "candidates born" in result.stdout
    assert result.stdout.count("\n") == 1
    assert RunResult.load(out).success and png.read_bytes()[:4] == b"\x89PNG"
    assert len(Library.load(learned)) > len(Library.load(lib))
    for bad, message in (
        (["navigate", "--goal", "1", "1"], "needs --library"),
        (["navigate", "--planner", "dwa", "--goal", "1", "1", "--save-library", str(learned)], "no library"),
        (["navigate", "--planner", "rrt", "--goal", "1", "1"], "--planner must be"),
        (["navigate", "--library", str(lib), "--goal", "1", "1", "--output", str(lib)], "never overwrites"),
        (["navigate", "--library", str(lib), "--goal", "1", "1", "--localization", "gps"], "--localization must"),
    ):
        monkeypatch.setattr(sys, "argv", ["mplog", *bad])
        with pytest.raises(SystemExit) as exit_info:
            main()
        err = capsys.readouterr().err
        assert exit_info.value.code == 2 and message in err and err.count("\n") == 1, err


def test_kiss_icp_closes_the_loop_and_logs_its_scans(tmp_path) -> None:
    from mplog.io.bag import open_bag
    from mplog.localization import LidarLocalizer
    from mplog.sim.lidar import Vlp16

    library = observed_library()
    world = World.load("lab")
    task = NavigationTask(world, library.robot, goal=(2.0, -1.0), faults=Faults(right_speed_cap=4.0), time_limit=10.0)
    localizer = LidarLocalizer(world, library.robot, np.random.default_rng(0), Vlp16(azimuth_step_deg=2.0))
    run = run_adaptive(task, library, localizer=localizer, log=tmp_path / "k.mcap")
    assert run.localization == "kiss-icp" and run.estimate is not None
    truth = run.trajectory.interpolate(run.estimate.t)
    error = np.hypot(*(run.estimate.poses[:, :2] - truth[:, :2]).T)
    assert np.median(error) < 0.05 and error.max() < 0.15
    assert run.success
    with open_bag(tmp_path / "k.mcap") as bag:
        scans = bag.topics["/velodyne_points"].count
    assert scans == localizer.odometry.stats.scans + localizer.odometry.stats.too_few_points
    assert scans == round((run.run_time - STOP_TIME) / 0.1)  # one a period, the standstill one included
