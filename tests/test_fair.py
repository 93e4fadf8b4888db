"""The fair rules, pinned: every arm of a scenario gets one task, one stop rule and one localization; success
needs no collision; the hard benchmark's scenarios are method-free and seeded, its runs resume, its statistics
are right, and bad input is a one-line error."""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from experiment_helpers import rendered_again
from fake_runs import straight_run

from mplog.cli import main
from mplog.experiments import arms as arms_module
from mplog.experiments import hard as hard_module
from mplog.experiments.arms import ArmInput, parse_arms
from mplog.experiments.clearance import closest_approach
from mplog.experiments.fairness import UnfairComparison, check_same_rules, rules_of
from mplog.experiments.hard import FAMILIES, ROUTE, HardSettings, draw_hard_scenarios, run_hard
from mplog.experiments.healthy_log import HealthyLog, HealthyLogSpec
from mplog.experiments.runner import Trial, run_trials
from mplog.experiments.scenarios import WorldCheck, speed_fraction
from mplog.experiments.stats import mcnemar, success_rate
from mplog.localization import WheelOdometryLocalizer, localizer_for
from mplog.planning.costmap import Costmap
from mplog.primitives.kinematic import designed_library
from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.sim.run_result import NavigationTask, RunResult
from mplog.world import World

ROBOT = Robot.load("jackal")


LAB_TASK = NavigationTask(World.load("lab"), ROBOT, goal=(1.5, 0.0), time_limit=4.0)


def test_success_needs_the_true_pose_within_the_tolerance_and_no_collision() -> None:
    clean, touched = straight_run(LAB_TASK), straight_run(LAB_TASK, collisions=3)
    assert clean.success and clean.reached and clean.contact_time == 0.0
    assert touched.reached and not touched.success and touched.contact_time == pytest.approx(0.3)
    assert not straight_run(LAB_TASK, end=(1.0, 0.0)).reached  # 0.5 m short
    assert "collided on the way" in touched.describe()


@pytest.mark.parametrize(
    ("rule", "other"),
    [
        ("stop_tolerance", {"stop_tolerance": 0.25}),
        ("time_limit", {"time_limit": 9.0}),
        ("world", {"world": World.load("open")}),
        ("goal", {"goal": (1.4, 0.0)}),
        ("faults", {"faults": Faults(left_speed_cap=5.0)}),
    ],
)
def test_arms_under_different_rules_are_refused(rule, other) -> None:
    same = {"a": rules_of(straight_run(LAB_TASK)), "b": rules_of(straight_run(LAB_TASK))}
    check_same_rules(same)
    changed = {
        "a": rules_of(straight_run(LAB_TASK)),
        "b": rules_of(straight_run(dataclasses.replace(LAB_TASK, **other))),
    }
    with pytest.raises(UnfairComparison, match=f"different {rule}"):
        check_same_rules(changed, "007")


def test_arms_on_different_localizations_are_refused() -> None:
    runs = {
        "ours": straight_run(LAB_TASK, localization="kiss-icp"),
        "dwa": straight_run(LAB_TASK, localization="wheel-odometry"),
    }
    with pytest.raises(UnfairComparison, match="scenario 3: arms ours and dwa ran with different localization"):
        check_same_rules({a: rules_of(r) for a, r in runs.items()}, "3")


@pytest.mark.slow
def test_every_arm_of_a_trial_runs_under_the_same_rules() -> None:
    """Ours (no adaptation) and the DWA on one short task and wheel odometry: both report the task's stop tolerance,
    time limit, world and localization; the DWA's xy_goal_tolerance is the stop tolerance, not the success radius;
    neither stopped farther than the stop tolerance (by its own localization) when it says it reached the goal."""
    task = dataclasses.replace(LAB_TASK, stop_tolerance=0.1)
    inputs = ArmInput(task, "wheel-odometry", designed_library(ROBOT).to_dict())
    [runs] = run_trials([Trial("0", task, {})], ("ours-no-adapt", "dwa"), inputs)
    for run in runs.values():
        assert run.localization == "wheel-odometry" and run.stop_tolerance == 0.1 and run.time_limit == 4.0
        assert run.world == "lab" and run.estimate is not None
        if run.end_reason == "goal reached":
            believed = run.estimate.poses[-1, :2]
            assert math.hypot(*(believed - np.array(task.goal))) <= 0.1 + 1e-9
    assert runs["dwa"].details["settings"]["dwa"]["xy_goal_tolerance"] == 0.1


def test_every_navigator_is_judged_at_rest_after_the_same_stop() -> None:
    """Ours, the DWA and MPPI on a task they cannot finish in 1 s: each stops at the time limit, sends a zero
    twist there and is given the same STOP_TIME to come to rest, so no arm is judged mid-motion."""
    from mplog.sim.rest import STOP_TIME

    task = dataclasses.replace(LAB_TASK, goal=(3.0, 0.0), time_limit=1.0)
    inputs = ArmInput(task, "ground-truth", designed_library(ROBOT).to_dict())
    [runs] = run_trials([Trial("0", task, {})], ("ours-no-adapt", "dwa", "mppi"), inputs)
    for arm, run in runs.items():
        assert run.end_reason == "time limit", arm
        assert run.run_time == pytest.approx(1.0 + STOP_TIME, abs=0.011), arm
        last = run.commands.t[-1]
        assert last == pytest.approx(1.0, abs=0.011) and run.commands.v[-1] == run.commands.w[-1] == 0.0, arm
        assert np.all(run.commands.t[:-1] < last), arm
        resting = run.trajectory.t >= run.trajectory.t[-1] - 0.1
        assert np.ptp(run.trajectory.poses[resting, 0]) < 0.01, arm  # at rest by the end


def test_wheel_odometry_is_the_same_for_every_method() -> None:
    """The localizer every arm gets integrates the encoders on the shipped calibration's track."""
    loc = localizer_for("wheel-odometry", LAB_TASK)
    assert isinstance(loc, WheelOdometryLocalizer) and loc.name == "wheel-odometry"
    from mplog.baseline.calibration import default_calibration

    assert loc.track_scale == default_calibration(ROBOT).track_scale
    with pytest.raises(Exception, match="localization 'gps'"):
        localizer_for("gps", LAB_TASK)


def test_the_paper_execution_arm_is_refused_until_it_exists() -> None:
    from mplog.adapt.navigate import NavigatorSettings

    has_it = "execution" in {f.name for f in dataclasses.fields(NavigatorSettings)}
    if has_it:
        assert parse_arms("ours-paper") == ("ours-paper",)
    else:
        with pytest.raises(Exception, match="ours-paper needs the paper's execution mode"):
            parse_arms("ours,ours-paper")
    assert parse_arms(" ours, dwa,ours ") == ("ours", "dwa")


def test_wilson_intervals_and_exact_mcnemar() -> None:
    none = success_rate([False] * 10)
    assert none.rate == 0.0 and none.low == pytest.approx(0.0, abs=1e-12)
    assert none.high == pytest.approx(0.2775, abs=1e-4)
    half = success_rate([True] * 5 + [False] * 5)
    assert (half.low, half.high) == (pytest.approx(0.2366, abs=1e-4), pytest.approx(0.7634, abs=1e-4))
    # Six scenarios only A solved, none only B: p = 2 * 0.5**6.
    test = mcnemar([True] * 6 + [True, False], [False] * 6 + [True, False])
    assert (test.only_first, test.only_second, test.both, test.neither) == (6, 0, 1, 1)
    assert test.p_value == pytest.approx(0.03125)
    assert mcnemar([True, False], [True, False]).p_value == 1.0


def test_closest_approach_of_the_chassis() -> None:
    """Driving along y = 0 in the lab: the box at (4.3, 0) (0.6 m deep, its face at x = 4.0) is approached to
    within the grid's cell of 4.0 - 3.5 - half the body's length."""
    task = NavigationTask(World.load("lab"), ROBOT, goal=(3.5, 0.0))
    costmap = Costmap.from_world(task.world, ROBOT.footprint_radius)
    gap = closest_approach(straight_run(task), costmap, ROBOT)
    expected = 4.0 - 3.5 - 0.5 * ROBOT.length
    assert expected - 0.06 <= gap <= expected + 1e-9


def test_hard_scenarios_are_seeded_method_free_and_in_turn() -> None:
    settings = HardSettings(n=8, seed=2, worlds=("warehouse", "office"), families=("cap-one", "low-friction"))
    drawn = draw_hard_scenarios(settings, ROBOT)
    again = draw_hard_scenarios(dataclasses.replace(settings, n=5), ROBOT)
    assert [h.to_dict() for h in again] == [h.to_dict() for h in drawn[:5]]
    assert [h.scenario.world for h in drawn] == ["warehouse", "office"] * 4
    assert [h.scenario.family for h in drawn] == ["one side capped"] * 2 + ["low friction"] * 2 + [
        "one side capped"
    ] * 2 + ["low friction"] * 2
    checks = {w: WorldCheck(World.load(w), ROBOT) for w in settings.worlds}
    for h in drawn:
        s = h.scenario
        assert ROUTE[0] <= s.grid_path_length <= ROUTE[1]
        assert checks[s.world].route(s.start, s.goal) == pytest.approx(s.grid_path_length)
        fraction = speed_fraction(s.faults, ROBOT)
        assert s.time_limit == math.ceil(10.0 + 4.0 * s.grid_path_length / fraction)
        assert len(h.warmups) == 2
    capped = Faults(left_speed_cap=2.0)
    assert speed_fraction(capped, ROBOT) == pytest.approx(2.0 * ROBOT.wheel_radius / 0.5)
    assert speed_fraction(Faults(friction=0.4), ROBOT) == pytest.approx(0.5)


def test_the_hard_experiment_writes_each_run_and_resumes(tmp_path, monkeypatch, mplog) -> None:
    """With two fake arms (one succeeds on even scenarios, one always): every run gets its file as it finishes;
    a second invocation runs nothing; deleting one file re-runs only that run; the report's numbers follow, and
    ``mplog experiment report`` renders them again from the folder to the same bytes."""
    calls: list[tuple[str, tuple[float, float]]] = []

    def fake(name: str, succeed_on_odd: bool):
        def drive(given: ArmInput) -> RunResult:
            calls.append((name, given.task.goal))
            index = next(i for i, h in enumerate(drawn) if h.scenario.goal == given.task.goal)
            end = given.task.goal if (index % 2 == 0 or succeed_on_odd) else given.task.start[:2]
            return straight_run(given.task, end=end, localization=given.localization)

        return drive

    monkeypatch.setitem(arms_module.ARMS, "ours", arms_module.Arm("ours", "ours", "fake ours", fake("ours", True)))
    monkeypatch.setitem(arms_module.ARMS, "dwa", arms_module.Arm("dwa", "dwa", "fake dwa", fake("dwa", False)))
    library = designed_library(ROBOT)
    healthy = HealthyLog(HealthyLogSpec(), tmp_path, library, True, 0.0)
    monkeypatch.setattr(hard_module, "healthy_library", lambda spec, cache: healthy)
    settings = HardSettings(n=4, arms=("ours", "dwa"), worlds=("office", "lab"), families=("cap-one", "payload"))
    drawn = draw_hard_scenarios(settings, ROBOT)
    out = tmp_path / "hard"
    result = run_hard(settings, out, tmp_path, "mplog experiment hard --n 4")
    assert len(calls) == 8 and result.ran == 8 and len(list((out / "runs").glob("*.json"))) == 8
    doc = json.loads((out / "hard.json").read_text())
    assert doc["format"] == "mplog.hard" and doc["command"] == "mplog experiment hard --n 4"
    assert doc["rules"]["stop_tolerance"] == 0.15 and doc["rules"]["localization"] == "ground-truth"
    every = doc["stats"]["by_family"]["all"]
    assert every["ours"]["success"]["successes"] == 4 and every["dwa"]["success"]["successes"] == 2
    assert doc["stats"]["paired"]["all"]["ours vs dwa"]["only_first"] == 2
    assert {r["arm"] for r in doc["runs"]} == {"ours", "dwa"} and all("closest_approach" in r for r in doc["runs"])
    md = (out / "hard.md").read_text()
    assert "| `ours` | 4/4 (100%;" in md and "| `ours` vs `dwa` | 2 | 0 | 2 | 0 |" in md
    for name in ("cap-one.png", "payload.png", "ablation.png"):
        assert (out / "figures" / name).read_bytes()[:4] == b"\x89PNG"
    again_files = rendered_again(out, tmp_path / "again", mplog)
    assert sorted(again_files) == ["figures/ablation.png", "figures/cap-one.png", "figures/payload.png", "hard.md"]
    assert all(again_files[name] == (out / name).read_bytes() for name in again_files)
    calls.clear()
    again = run_hard(settings, out, tmp_path, "mplog experiment hard --n 4")
    assert calls == [] and again.ran == 0 and again.rows == result.rows
    (out / "runs" / "002-dwa.json").unlink()
    run_hard(settings, out, tmp_path, "mplog experiment hard --n 4")
    assert calls == [("dwa", drawn[2].scenario.goal)]
    # A world file edited under the same name (here the lab's boxes grow taller) reuses none of its runs.
    calls.clear()
    real_load = hard_module.World.load

    def edited(name):
        world = real_load(name)
        taller = tuple(dataclasses.replace(b, size=(*b.size[:2], b.size[2] + 0.5)) for b in world.boxes)
        return dataclasses.replace(world, boxes=taller) if name == "lab" else world

    monkeypatch.setattr(hard_module.World, "load", staticmethod(edited))
    run_hard(settings, out, tmp_path, "mplog experiment hard --n 4")
    lab = {h.scenario.goal for h in drawn if h.scenario.world == "lab"}
    assert sorted(calls) == sorted((arm, goal) for arm in ("ours", "dwa") for goal in lab)
    # Changed code reuses nothing.
    calls.clear()
    monkeypatch.setattr(hard_module, "code_hash", lambda: "another version of the code")
    run_hard(settings, out, tmp_path, "mplog experiment hard --n 4")
    assert len(calls) == 8


def test_the_code_hash_follows_every_source_file(tmp_path, monkeypatch) -> None:
    import mplog.provenance as provenance

    package = tmp_path / "mplog"
    (package / "sub").mkdir(parents=True)
    (package / "provenance.py").write_text("x = 1\n")
    (package / "sub" / "a.py").write_text("y = 2\n")
    monkeypatch.setattr(provenance, "__file__", str(package / "provenance.py"))
    before = provenance.code_hash()
    assert provenance.code_hash() == before
    (package / "sub" / "a.py").write_text("y = 3\n")
    assert provenance.code_hash() != before


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--arms", "ours,teleport"], "unknown arm 'teleport'"),
        (["--worlds", "moon"], "unknown world 'moon'"),
        (["--families", "cap-one,meteor"], "--families: unknown family ['meteor']"),
        (["--n", "-3"], "--n must be at least 1"),
        (["--localization", "gps"], "--localization"),
        (["--stop-tolerance", "0"], "--stop-tolerance"),
    ],
)
def test_bad_hard_options_are_one_line_errors(args, message, monkeypatch, capsys, tmp_path: Path) -> None:
    monkeypatch.setattr(sys, "argv", ["mplog", "experiment", "hard", *args, "--cache", str(tmp_path)])
    with pytest.raises(SystemExit) as exit_info:
        main()
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and message in err and err.count("\n") == 1


def test_every_family_has_a_command_line_name() -> None:
    from mplog.experiments.scenarios import FAMILY_NAMES

    assert sorted(FAMILIES.values()) == sorted(FAMILY_NAMES)


def test_the_command_line_defaults_are_the_experiments_own() -> None:
    from mplog.cli import experiment as cli

    settings = HardSettings()
    assert cli.HARD_N.default == settings.n
    assert tuple(cli.WORLDS.default.split(",")) == settings.worlds
    assert tuple(cli.FAMILIES.default.split(",")) == settings.families
    assert all(name in cli.FAMILIES.help for name in FAMILIES)


def test_a_mid_run_fault_starts_inside_the_run_and_scales_the_time_limit_as_if_there_from_the_start() -> None:
    from mplog.experiments.scenarios import FaultRanges, draw_faults, speed_fraction

    ranges = FaultRanges(cap=(3.0, 3.0), onset=(5.0, 20.0))
    faults, words = draw_faults("one side capped mid-run", np.random.default_rng(1), ranges)
    (schedule,) = faults.schedule
    assert schedule.name in ("left_speed_cap", "right_speed_cap") and schedule.value == 3.0
    assert 5.0 <= schedule.start <= 20.0 and "from" in words
    assert faults.left_speed_cap is None and faults.right_speed_cap is None  # healthy before it starts
    assert getattr(faults.at(schedule.start + 10.0, ROBOT.max_wheel_speed), schedule.name) == 3.0
    capped, _ = draw_faults("one side capped", np.random.default_rng(1), ranges)
    assert speed_fraction(faults, ROBOT) == speed_fraction(capped, ROBOT) < 1.0


def test_the_warehouse_aisles_and_the_office_doorways_are_as_described() -> None:
    """Shelving aisles 1.0 to 1.4 m wide between the rows; 0.9 m doorways the robot's disk can pass."""
    warehouse = World.load("warehouse")
    shelves = sorted(
        {(b.center[1] - 0.5 * b.size[1], b.center[1] + 0.5 * b.size[1]) for b in warehouse.boxes if b.size[2] == 2.0}
    )
    gaps = [round(nxt[0] - cur[1], 3) for cur, nxt in pairwise(shelves)]
    assert len(shelves) == 6 and all(1.0 <= g <= 1.4 for g in gaps) and {1.0, 1.4} <= set(gaps)
    office = World.load("office")
    check = WorldCheck(office, ROBOT)
    for y in (0.85, -0.85):
        wall = sorted(
            (b.center[0] - 0.5 * b.size[0], b.center[0] + 0.5 * b.size[0]) for b in office.boxes if b.center[1] == y
        )
        doors = [(a[1], b[0]) for a, b in pairwise(wall)]
        assert len(doors) == 5 and all(hi - lo == pytest.approx(0.9) for lo, hi in doors)
        for lo, hi in doors:
            assert bool(check.costmap.is_traversable([0.5 * (lo + hi), y]))


@pytest.mark.slow
def test_runs_on_a_dask_scheduler_are_the_runs_of_local_processes() -> None:
    """The same trial and arms by a scheduler's address (a LocalCluster of one worker process, as a remote cluster
    would run them) and in this process: the same run, number for number."""
    from distributed import LocalCluster

    task = dataclasses.replace(LAB_TASK, time_limit=3.0)
    inputs = ArmInput(task, "ground-truth", designed_library(ROBOT).to_dict())
    trials = [Trial("0", task, {})]
    [local] = run_trials(trials, ("ours-no-adapt", "dwa"), inputs)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        [remote] = run_trials(trials, ("ours-no-adapt", "dwa"), inputs, scheduler=cluster.scheduler_address)
    assert set(remote) == set(local) == {"ours-no-adapt", "dwa"}
    for arm, run in local.items():
        np.testing.assert_array_equal(remote[arm].trajectory.poses, run.trajectory.poses)
        assert remote[arm].end_reason == run.end_reason and remote[arm].success == run.success


def test_an_experiment_on_a_scheduler_refuses_local_jobs_and_an_unreachable_address() -> None:
    from mplog.errors import ConfigError, InputError

    inputs = ArmInput(LAB_TASK, "ground-truth", designed_library(ROBOT).to_dict())
    with pytest.raises(ConfigError, match="--jobs is for processes on this machine"):
        run_trials([Trial("0", LAB_TASK, {})], ("dwa",), inputs, jobs=2, scheduler="tcp://127.0.0.1:9")
    with pytest.raises(InputError, match="cannot reach a Dask scheduler"):
        run_trials([Trial("0", LAB_TASK, {})], ("dwa",), inputs, scheduler="tcp://127.0.0.1:9")


@pytest.mark.slow
def test_an_interrupted_parallel_experiment_stops_its_workers() -> None:
    """Ctrl-C (here raised where the first finished run is handed over) ends run_trials with the interrupt, and
    no worker process is left running the queued runs."""
    import multiprocessing

    task = dataclasses.replace(LAB_TASK, time_limit=2.0)
    inputs = ArmInput(task, "ground-truth", designed_library(ROBOT).to_dict())
    seen: list[tuple[int, str]] = []

    def interrupt(i: int, arm: str, run: RunResult) -> None:
        seen.append((i, arm))
        raise KeyboardInterrupt

    trials = [Trial(str(i), task, {}) for i in range(4)]
    with pytest.raises(KeyboardInterrupt):
        run_trials(trials, ("ours-no-adapt", "dwa"), inputs, jobs=2, on_run=interrupt)
    assert len(seen) == 1 and multiprocessing.active_children() == []
