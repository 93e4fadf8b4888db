"""Open-loop verification: per-step comparison, the fault shows, outputs and figure written, the CLI."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from adapt_helpers import observed_library
from typer.testing import CliRunner

from mplog.adapt.verify import verify_plan, write_verification
from mplog.cli import app, main
from mplog.io.bag import open_bag
from mplog.planning.astar import MotionPlanner
from mplog.planning.costmap import Costmap
from mplog.planning.plan import Plan
from mplog.sim.faults import Faults
from mplog.sim.run_result import NavigationTask, RunResult
from mplog.world import World

GOAL = (2.5, 1.0)


@pytest.fixture(scope="module")
def setting():
    library = observed_library()
    world = World.load("open")
    planner = MotionPlanner(library.enabled_exemplars(), Costmap.from_world(world, library.robot.footprint_radius))
    plan = planner.plan((0.0, 0.0, 0.0), GOAL)
    return library, world, plan


def _task(library, world, faults=None) -> NavigationTask:
    return NavigationTask(world, library.robot, goal=GOAL, faults=faults or Faults())


def test_healthy_replay_keeps_every_step_and_ends_near_the_goal(setting) -> None:
    library, world, plan = setting
    checked = verify_plan(plan, _task(library, world))
    assert len(checked.steps) == len(plan.steps) and checked.consistent_steps == len(plan.steps)
    # Measured 0.033 m, at the first step: it starts from rest, while its primitive was observed rolling, and
    # the robot accelerates at about 5.4 m/s^2 (its rear motors' torque once the load is on them), so it lags
    # v^2 / 2a = 3.3 cm at 0.6 m/s. Measured 0.276 m from the goal.
    assert max(s.motion_error[0] for s in checked.steps) < 0.04
    assert checked.run.distance_to_goal < 0.3
    assert checked.run.planner == "open-loop" and not checked.run.collided
    # The step bookkeeping chains: each step starts where the previous one really ended.
    for a, b in zip(checked.steps, checked.steps[1:], strict=False):
        np.testing.assert_allclose(a.actual_end, b.actual_start)
        assert a.t_end == pytest.approx(b.t_start)


def test_a_capped_wheel_shows_in_the_steps_and_misses_the_goal(setting) -> None:
    library, world, plan = setting
    checked = verify_plan(plan, _task(library, world, Faults(right_speed_cap=3.0)))
    assert checked.consistent_steps < len(plan.steps)
    assert checked.run.distance_to_goal > 0.5
    worst = max(checked.steps, key=lambda s: s.motion_error[0])
    assert not worst.consistent and worst.motion_error[0] > 0.07
    assert checked.steps[-1].map_error[0] > 0.5  # the map-frame error accumulates where each step's need not
    # Right wheels capped at 3 rad/s: their actual speed never exceeds it, though more was commanded.
    right = checked.run.wheels.actual[:, [1, 3]]
    assert right.max() <= 3.0 + 0.05 and checked.run.wheels.commanded[:, [1, 3]].max() > 3.5


def test_outputs_figure_and_log(setting, tmp_path) -> None:
    library, world, plan = setting
    checked = verify_plan(plan, _task(library, world, Faults(left_speed_cap=4.0)), log=tmp_path / "v.mcap")
    out, png = write_verification(checked, tmp_path / "v.json", tmp_path / "v.png")
    run = RunResult.load(out)
    assert len(run.details["steps"]) == len(plan.steps) and run.faults.left_speed_cap == 4.0
    assert run.distance_to_goal == pytest.approx(checked.run.distance_to_goal)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    with open_bag(tmp_path / "v.mcap") as bag:
        assert bag.topics["/cmd_vel"].count == sum(len(s.dt) for s in plan.steps) + 1  # and the stop
        assert bag.topics["/mplog/plan"].count == 1


def test_cli_verify_and_its_errors(setting, tmp_path, monkeypatch, capsys) -> None:
    plan = setting[2]
    plan_file = plan.save(tmp_path / "plan.json")
    out, png = tmp_path / "r.json", tmp_path / "r.png"
    args = ["verify", str(plan_file), "--world", "open", "--fault", "right_speed_cap=3", "--output", str(out)]
    result = CliRunner().invoke(app, [*args, "--plot", str(png)])
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith("verified ") and result.stdout.count("\n") == 1
    assert "outside 0.25 m" in result.stdout
    assert out.is_file() and png.is_file()
    for bad, message in (
        (["verify", str(tmp_path / "none.json"), "--output", str(out)], "no such file"),
        (["verify", str(plan_file), "--output", str(plan_file)], "never overwrites its inputs"),
        (
            ["verify", str(plan_file), "--world", "open", "--fault", "left_speed_cap=-1", "-o", str(out)],
            "greater than 0",
        ),
        (["verify", str(plan_file), "--output", str(out)], "does not record the world it was planned on; give --world"),
    ):
        monkeypatch.setattr(sys, "argv", ["mplog", *bad])
        with pytest.raises(SystemExit) as exit_info:
            main()
        err = capsys.readouterr().err
        assert exit_info.value.code == 2 and message in err and err.count("\n") == 1
    assert Plan.load(plan_file).steps  # the input was left alone
    assert Path(plan_file).read_text().startswith("{")
