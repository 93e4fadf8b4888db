"""``mplog experiment table1`` end to end on a tiny configuration with its three default arms (ours, move_base
with the DWA, Nav2 with MPPI); those arms' runs, the same in one process or two and in any arm order; the
commands' plumbing (table1's rows, the suite's records and report) on fake arms; the suite's draws; helpers.

The healthy log is 20 s with a coarse lidar (4 degrees), clustered into about 10: enough motion primitives
to plan with, built once for the module in a shared cache (the second command finds it there).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from experiment_helpers import rendered_again
from fake_runs import straight_run
from hang import HANG
from typer.testing import CliRunner

from mplog import __version__
from mplog.cli import app, main
from mplog.experiments import arms as arms_module
from mplog.experiments import suite as suite_module
from mplog.experiments import table1 as table1_module
from mplog.experiments.arms import ArmInput
from mplog.experiments.healthy_log import HealthyLog, HealthyLogSpec, healthy_library
from mplog.experiments.runner import Trial, run_trials, state_at
from mplog.experiments.scenarios import CLEARANCE, FaultRanges, draw_faults
from mplog.experiments.suite import DISTANCES, FAMILIES, draw_scenarios
from mplog.experiments.suite_report import aborts as suite_aborts
from mplog.experiments.suite_report import end_reasons
from mplog.experiments.table1_paper import PAPER
from mplog.planning.costmap import Costmap
from mplog.planning.grid_search import grid_astar
from mplog.primitives.kinematic import designed_library
from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.sim.run_result import NavigationTask, RunResult, WheelSpeeds
from mplog.timeseries import Commands, Trajectory
from mplog.world import World

REPO = Path(__file__).resolve().parents[1]
TINY = ["--duration", "20", "--azimuth-step", "4", "--clusters", "10"]
TINY_SPEC = HealthyLogSpec(duration=20.0, azimuth_step=4.0, clusters=10)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("experiment-cache")


@pytest.fixture(scope="module")
def library(cache):
    return healthy_library(TINY_SPEC, cache).library


def _run(args: list[str]):
    result = CliRunner().invoke(app, ["experiment", *args])
    assert result.exit_code == 0, result.output
    return result.stdout


def _table1(out, cache, *extra: str) -> str:
    args = ["table1", "--output", str(out), "--cache", str(cache), *TINY, *extra]
    return _run([*args, "--condition", "left", "--goal", "3", "2", "--time-limit", "8"])


@pytest.mark.slow
def test_table1_end_to_end(tmp_path, cache, library, mplog) -> None:
    """One real run of every default arm: the records, the paper's recording rule, the report and its figures."""
    stdout = _table1(tmp_path / "a", cache)
    assert stdout.startswith("Table I: 1 case; within 0.25 m: ours ") and stdout.count("\n") == 1
    assert ", move_base (DWA) " in stdout and ", Nav2 (MPPI) " in stdout
    doc = json.loads((tmp_path / "a" / "table1.json").read_text())
    assert doc["format"] == "mplog.table1" and doc["mplog_version"] == __version__ and doc["seed"] == 0
    assert doc["command"].startswith("mplog experiment table1 --output ") and "--condition left" in doc["command"]
    assert doc["library"]["cached"] and doc["library"]["clusters"] == len(library)
    assert list(doc["arms"]) == ["ours", "dwa", "mppi"]
    rows = doc["rows"]
    assert [(r["condition"], r["method"], r["goal"]) for r in rows] == [
        ("left", "ours", [3, 2]),
        ("left", "dwa", [3, 2]),
        ("left", "mppi", [3, 2]),
    ]
    for row in rows:
        assert row["faults"]["left_speed_cap"] == 5.0 and row["faults"]["right_speed_cap"] is None
        x, y, _ = row["end_point"]
        assert row["distance_to_goal"] == pytest.approx(math.hypot(x - 3.0, y - 2.0))
        assert row["reached"] == (row["distance_to_goal"] <= 0.25)
        assert row["success"] == (row["reached"] and row["collision_samples"] == 0)
        assert row["stop_tolerance"] == 0.15 and row["time_limit"] == 8.0
        assert 0.0 < row["run_time"] <= 8.0 + 0.6 and row["path_length"] > 0.5  # mp stops for 0.5 s at the end
    ours, dwa, mppi = rows
    assert "adaptation" in ours and "local_planner_failures" in dwa and "controller_failures" in mppi
    assert "at_ours_end" not in ours
    for baseline in (dwa, mppi):  # the paper's recording rule, for every baseline
        at = baseline["at_ours_end"]
        assert at["ours_ended_at"] == ours["run_time"]
        assert at["t"] == pytest.approx(min(ours["run_time"], baseline["run_time"]))
    assert doc["library"]["clustering"]["action"] == "cluster"  # the clustering's history entry
    md = (tmp_path / "a" / "table1.md").read_text()
    assert md.startswith("# Table I reproduced: ours against move_base (DWA) and Nav2 (MPPI) under degraded")
    for label in ("move_base (DWA)", "Nav2 (MPPI)"):  # ours' end, not the baseline's
        assert f"| Left Constrained | (3, 2) | {ours['run_time']:.2f} | {label} | " in md
    assert f"Seed 0, mplog {__version__}" in md and doc["command"] in md
    paper = PAPER[("left", "dwa", (3.0, 2.0))]
    assert f"| move_base (DWA) | (3, 2) | {paper[0]:.2f} / {dwa['path_length']:.2f} |" in md  # the paper beside ours
    assert f"| {paper[4]} / **{int(dwa['success'])}** |" in md
    assert f"| Nav2 (MPPI) | (3, 2) | - / {mppi['path_length']:.2f} |" in md  # the paper had no MPPI
    for name in ("wheels_left.png", "paths_left.png"):
        assert (tmp_path / "a" / "figures" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"figures/{name}" in md
    assert rendered_again(tmp_path / "a", tmp_path / "again", mplog) == {"table1.md": md.encode()}


def _fake_arms(monkeypatch, tmp_path) -> None:
    """Ours, the DWA and MPPI replaced by fakes (``straight_run``) that end apart: ours at the goal, the DWA half
    way, MPPI at the goal but after a collision (reached, not a success); the healthy library is the designed one
    (nothing is synthesized)."""
    healthy = HealthyLog(TINY_SPEC, tmp_path, designed_library(Robot.load("jackal")), True, 0.0)
    for module in (table1_module, suite_module):
        monkeypatch.setattr(module, "healthy_library", lambda spec, cache: healthy)

    def ours(given: ArmInput) -> RunResult:
        counts = {"steps": 4, "upvotes": 3, "downvotes": 1}
        lists = {"candidates_born": [], "candidates_promoted": [], "clusters_disabled": []}
        return straight_run(given.task, details={"adaptation": {**counts, **lists}})

    def dwa(given: ArmInput) -> RunResult:
        (sx, sy, _), (gx, gy) = given.task.start, given.task.goal
        return straight_run(given.task, end=(0.5 * (sx + gx), 0.5 * (sy + gy)))

    def mppi(given: ArmInput) -> RunResult:
        return straight_run(given.task, collisions=2)

    for name, drive in (("ours", ours), ("dwa", dwa), ("mppi", mppi)):
        real = arms_module.ARMS[name]
        monkeypatch.setitem(arms_module.ARMS, name, arms_module.Arm(name, real.label, real.description, drive))


def test_table1_rows_follow_the_arms_given(tmp_path, monkeypatch) -> None:
    """On fake arms: a run of two arms, in another order, has their rows only, in that order, with the numbers of
    the run of all three (each arm's run lands in its own row)."""
    _fake_arms(monkeypatch, tmp_path)
    _table1(tmp_path / "all", tmp_path)
    _table1(tmp_path / "two", tmp_path, "--arms", "dwa,ours")
    every, two = (json.loads((tmp_path / name / "table1.json").read_text())["rows"] for name in ("all", "two"))

    def numbers(rows):
        return [{k: v for k, v in r.items() if k not in ("wall_time", "cpu_time")} for r in rows]

    assert [(r["method"], r["reached"], r["success"]) for r in every] == [
        ("ours", True, True),
        ("dwa", False, False),
        ("mppi", True, False),
    ]
    assert [r["method"] for r in two] == ["dwa", "ours"] and numbers(two) == numbers(every)[1::-1]


@pytest.mark.slow
def test_runs_do_not_depend_on_the_jobs_or_the_arms_before_them(library) -> None:
    """Every default arm on two short lab tasks under the left cap, in one process and in two, and in another
    arm order: the same runs, number for number (each run starts from its own copy of the library)."""
    world = World.load("lab")
    trials = [
        Trial(
            str(i),
            NavigationTask(world, library.robot, goal=goal, faults=Faults(left_speed_cap=5.0), time_limit=2.0),
            {},
        )
        for i, goal in enumerate(((1.5, 0.5), (1.0, -0.5)))
    ]
    inputs = ArmInput(trials[0].task, "ground-truth", library.to_dict())
    alone = run_trials(trials, ("ours", "dwa", "mppi"), inputs)
    pooled = run_trials(trials, ("ours", "dwa", "mppi"), inputs, jobs=2)
    reordered = run_trials(trials, ("mppi", "dwa", "ours"), inputs)
    for runs in (pooled, reordered):
        for trial_alone, trial_runs in zip(alone, runs, strict=True):
            assert set(trial_runs) == set(trial_alone)
            for arm, run in trial_alone.items():
                np.testing.assert_array_equal(trial_runs[arm].trajectory.poses, run.trajectory.poses, err_msg=arm)
                np.testing.assert_array_equal(trial_runs[arm].commands.v, run.commands.v, err_msg=arm)
                assert trial_runs[arm].end_reason == run.end_reason, arm
    assert [list(r) for r in reordered] == [["mppi", "dwa", "ours"]] * 2


def test_suite_end_to_end(tmp_path, monkeypatch, mplog) -> None:
    """The suite's draws, records, totals and report on fake arms (the arms themselves are tested above and in
    their own modules); ``-j`` reaches the runner."""
    _fake_arms(monkeypatch, tmp_path)
    jobs: list[int] = []
    real_run_trials = suite_module.run_trials

    def in_this_process(trials, arms, inputs, jobs_given, **kwargs):
        jobs.append(jobs_given)  # the fakes live in this process only
        return real_run_trials(trials, arms, inputs, 1, **kwargs)

    monkeypatch.setattr(suite_module, "run_trials", in_this_process)
    out = tmp_path / "suite"
    stdout = _run(
        ["suite", "--n", "2", "--seed", "0", "--output", str(out), "--cache", str(tmp_path), *TINY, "-j", "2"]
    )
    assert jobs == [2]
    assert stdout.startswith("suite: 2 scenarios in lab, open; ") and stdout.count("\n") == 1
    assert "m without collision: ours 2/2, move_base (DWA) 0/2, Nav2 (MPPI) 0/2;" in stdout
    doc = json.loads((out / "suite.json").read_text())
    assert doc["format"] == "mplog.suite" and doc["n"] == 2 and list(doc["arms"]) == ["ours", "dwa", "mppi"]
    assert [s["world"] for s in doc["scenarios"]] == ["lab", "open"]
    assert [(r["scenario"], r["method"]) for r in doc["runs"]] == [
        (i, arm) for i in (0, 1) for arm in ("ours", "dwa", "mppi")
    ]
    assert [r["success"] for r in doc["runs"]] == [True, False, False] * 2
    total = next(f for f in doc["families"] if f["family"] == "all")
    for k, arm in enumerate(("ours", "dwa", "mppi")):
        mine = doc["runs"][k::3]
        assert total[arm]["runs"] == 2 and total[arm]["successes"] == sum(r["success"] for r in mine)
    # The scenarios are the ones the library draws (the command drew them the same way).
    drawn = draw_scenarios(2, 0, Robot.load("jackal"))
    assert json.loads(json.dumps([s.to_dict() for s in drawn])) == doc["scenarios"]
    md = (out / "suite.md").read_text()
    assert "| **all** | 2 |" in md and "suite.png" in md
    assert "| ours: success |" in md and "| move_base (DWA): success |" in md and "| Nav2 (MPPI): success |" in md
    assert "| limit (s) | ours | move_base (DWA) | Nav2 (MPPI) |" in md
    assert (out / "suite.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    again = rendered_again(out, tmp_path / "again", mplog)
    assert again == {name: (out / name).read_bytes() for name in ("suite.md", "suite.png")}


@pytest.mark.parametrize("family", FAMILIES)
def test_fault_draws_stay_in_their_ranges(family) -> None:
    rng = np.random.default_rng(5)
    r = FaultRanges()
    CAP_RANGE, TYRE_RANGE, PAYLOAD_RANGE, TORQUE_RANGE = r.cap, r.tyre, r.payload, r.torque
    for _ in range(30):
        faults, words = draw_faults(family, rng)
        caps = [c for c in (faults.left_speed_cap, faults.right_speed_cap) if c is not None]
        scales = [s for s in faults.wheel_radius_scales if s != 1.0]
        if family == "one side capped":
            assert len(caps) == 1 and CAP_RANGE[0] <= caps[0] <= CAP_RANGE[1]
        elif family == "both capped":
            assert len(caps) == 2 and caps[0] == caps[1] and CAP_RANGE[0] <= caps[0] <= CAP_RANGE[1]
        elif family == "soft tyres, one side":
            fl, fr, rl, rr = faults.wheel_radius_scales
            assert (fl == rl != 1.0 and fr == rr == 1.0) or (fr == rr != 1.0 and fl == rl == 1.0)
            assert all(TYRE_RANGE[0] <= s <= TYRE_RANGE[1] for s in scales)
        elif family == "payload":
            assert PAYLOAD_RANGE[0] <= faults.payload_kg <= PAYLOAD_RANGE[1]
        else:
            assert TORQUE_RANGE[0] <= faults.torque_scale <= TORQUE_RANGE[1]
        assert words and faults != Faults()
        if family not in ("one side capped", "both capped"):
            assert not caps
        if family != "soft tyres, one side":
            assert not scales


def test_scenarios_are_reachable_seeded_and_prefix_stable(library) -> None:
    five = draw_scenarios(5, 3, library.robot)
    assert [s.to_dict() for s in draw_scenarios(3, 3, library.robot)] == [s.to_dict() for s in five[:3]]
    assert [s.to_dict() for s in draw_scenarios(5, 4, library.robot)] != [s.to_dict() for s in five]
    assert [s.family for s in five] == [FAMILIES[0], FAMILIES[0], FAMILIES[1], FAMILIES[1], FAMILIES[2]]
    for s in five:
        world = World.load(s.world)
        costmap = Costmap.from_world(world, library.robot.footprint_radius)
        for xy in (s.start[:2], s.goal):
            assert costmap.clearance_at(xy) >= library.robot.footprint_radius + CLEARANCE
        lo, hi = DISTANCES[s.world]
        assert lo <= math.hypot(s.goal[0] - s.start[0], s.goal[1] - s.start[1]) <= hi
        assert grid_astar(costmap, s.start[:2], s.goal).length == pytest.approx(s.grid_path_length)
        assert s.time_limit >= 10.0 + 5.0 * s.grid_path_length


def test_state_at_a_time_inside_a_run() -> None:
    t = np.linspace(0.0, 4.0, 9)
    poses = np.column_stack([0.5 * t, np.zeros_like(t), np.zeros_like(t)])
    run = RunResult(
        planner="dwa", world="lab", robot="jackal", start=(0.0, 0.0, 0.0), goal=(3.0, 0.0),
        trajectory=Trajectory(t, poses), commands=Commands(t, np.full(9, 0.5), np.zeros(9)),
        wheels=WheelSpeeds(t, np.zeros((9, 4)), np.zeros((9, 4))),
    )  # fmt: skip
    at = state_at(run, 1.25)
    assert at["t"] == 1.25 and at["end_point"][0] == pytest.approx(0.625)
    assert at["path_length"] == pytest.approx(0.625) and at["distance_to_goal"] == pytest.approx(2.375)
    end = state_at(run, 99.0)  # past the end: the run's end
    assert end["t"] == 4.0 and end["path_length"] == pytest.approx(run.path_length)


REBUILD = """
import sys
from pathlib import Path
import numpy as np
from mplog.experiments.healthy_log import HealthyLog, HealthyLogSpec, healthy_library
spec = HealthyLogSpec(duration=20.0, azimuth_step=4.0, clusters=10)
a, b = (healthy_library(spec, Path(sys.argv[1]) / name).library for name in ("a", "b"))
same = [c.id for c in a] == [c.id for c in b] and all(
    np.array_equal(x.exemplar.path, y.exemplar.path) and np.array_equal(x.exemplar.commands, y.exemplar.commands)
    and [(m.end_pose, m.distance) for m in x.members] == [(m.end_pose, m.distance) for m in y.members]
    for x, y in zip(a, b)
)
print("same" if same else "different")
"""


@pytest.mark.slow
def test_the_library_is_rebuilt_bit_for_bit(tmp_path) -> None:
    """Two builds from nothing (synthesis, extraction with one KISS-ICP thread, clustering) give the same
    library: closed-loop runs amplify even last-bit differences in the primitives. In a fresh process, since
    KISS-ICP fixes its thread count at the first registration a process makes (other tests made theirs)."""
    env = {**os.environ, "PYTHONPATH": str(REPO), "MPLOG_NO_PROGRESS": "1"}
    done = subprocess.run(
        [sys.executable, "-c", REBUILD, str(tmp_path)], capture_output=True, text=True, env=env, timeout=HANG
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "same"


def test_cache_key_follows_the_spec() -> None:
    assert HealthyLogSpec().key == HealthyLogSpec().key
    assert len({HealthyLogSpec(seed=1).key, HealthyLogSpec().key, HealthyLogSpec(clusters=12).key}) == 3


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["table1", "--condition", "sideways"], "condition"),
        (["table1", "--goal", "3"], "--goal"),
        (["table1", "--localization", "gps"], "--localization"),
        (["table1", "--arms", "dwa,mppi"], "include ours"),
        (["table1", "--arms", "teleport"], "unknown arm 'teleport'"),
        (["suite", "--arms", ","], "--arms: give one or more of"),
        (["suite", "--n", "0"], "--n must be at least 1"),
        (["suite", "--duration", "2"], "at least 10 s"),
    ],
)
def test_bad_options_are_one_line_errors(args, message, monkeypatch, capsys, tmp_path) -> None:
    monkeypatch.setattr(sys, "argv", ["mplog", "experiment", *args, "--cache", str(tmp_path)])
    with pytest.raises(SystemExit) as exit_info:
        main()
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and message in err and err.count("\n") == 1


def test_the_suite_explains_the_baselines_aborts_by_arm_and_kind():
    def row(i, method, reason, end, failure=""):
        return {"scenario": i, "world": "lab", "method": method, "success": False, "end_reason": reason,
                "end_point": [*end, 0.0], "last_planning_failure": failure}  # fmt: skip

    velocity, plan = "aborted: no valid velocity after recoveries", "aborted: no valid plan after recoveries"
    rows = [
        row(3, "dwa", velocity, (3.65, 0.0)),  # 0.35 m from the box at (4.3, 0)
        row(5, "dwa", velocity, (3.75, 0.3)),  # 0.25 m from it
        row(7, "dwa", plan, (0.0, 0.0), "global planner: no path from (0.00, 0.00) to the goal: every way out"),
        row(7, "ours", "no plan: whatever", (0.0, 0.0)),
        row(9, "dwa", "time limit", (0.0, 0.0)),
        row(9, "mppi", "aborted: controller patience exceeded after 6 recoveries", (3.65, 0.0)),
    ]
    aborts = suite_aborts(rows, 0.33)
    assert [(a["method"], a["runs"]) for a in aborts] == [("dwa", 1), ("dwa", 2), ("mppi", 1)]
    assert aborts[0]["end_reason"] == plan
    np.testing.assert_allclose(aborts[1]["end_clearance"], [0.25, 0.35], atol=1e-9)
    assert aborts[1]["scenarios"] == [3, 5] and aborts[1]["last_planning_failures"] == {}
    text = "\n".join(end_reasons({"runs": rows, "aborts": aborts}, ("ours", "dwa", "mppi")))
    assert "- move_base (DWA)'s 2 aborts for no valid velocity after recoveries (scenarios 3, 5)" in text
    assert "ended 0.25 to 0.35 m from the nearest obstacle" in text
    assert "(scenarios 7): it ran its recoveries and gave up; the robot ended more than 0.50 m" in text
    assert "- Nav2 (MPPI)'s 1 aborts for controller patience exceeded after 6 recoveries (scenarios 9)" in text
    assert "- Nav2 (MPPI) ended by: aborted 1 (0 within the tolerance)." in text
    assert "the global planner's last failure: global planner: no path from to the goal: every way out (1)" in text


@pytest.mark.parametrize("command", ["suite", "table1"])
def test_an_unreachable_scheduler_is_a_one_line_error(command, cache, library, monkeypatch, capsys, tmp_path) -> None:
    """--scheduler reaches the runner from both commands (the library is cached, so this fails fast)."""
    args = ["mplog", "experiment", command, "--arms", "ours" if command == "table1" else "dwa", "--cache", str(cache)]
    args += TINY
    args += ["--n", "1"] if command == "suite" else ["--condition", "left", "--goal", "3", "2"]
    monkeypatch.setattr(sys, "argv", [*args, "--scheduler", "tcp://127.0.0.1:9", "--output", str(tmp_path)])
    with pytest.raises(SystemExit) as exit_info:
        main()
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "cannot reach a Dask scheduler" in err and err.count("\n") == 1
