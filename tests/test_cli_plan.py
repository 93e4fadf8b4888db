"""``mplog plan`` end to end: files in, plan, PNG and MCAP out; one-line errors with exit code 2."""

from __future__ import annotations

import hashlib
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hang import HANG
from mplog_cli import invoke
from planning_helpers import arc
from typer.testing import CliRunner

from mplog.cli import app, main
from mplog.io.map_files import save_map
from mplog.planning.plan import Plan
from mplog.primitives.primitive import save_primitives
from mplog.world import World

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> Path:
    """The designed library a planner oblivious to degradation would use, made by its command."""
    path = tmp_path_factory.mktemp("lib") / "designed.json"
    assert invoke("library", "from-kinematics", "--robot", "jackal", "--output", path) == 0
    return path


def _run(args: list[str]) -> tuple[int, str, str]:
    result = CliRunner().invoke(app, args)
    return result.exit_code, result.stdout, result.output


def _run_main(args: list[str], monkeypatch, capsys) -> tuple[int, str]:
    """Through ``main()``, as the installed command runs: user errors become one line and exit code 2."""
    monkeypatch.setattr(sys, "argv", ["mplog", *args])
    with pytest.raises(SystemExit) as exit_info:
        main()
    return int(exit_info.value.code or 0), capsys.readouterr().err


def test_plan_in_the_lab_writes_plan_plot_and_mcap(tmp_path, library):
    out, png, mcap = tmp_path / "plan.json", tmp_path / "plan.png", tmp_path / "plan.mcap"
    before = hashlib.sha256(library.read_bytes()).hexdigest()
    code, stdout, output = _run(
        ["plan", "--library", str(library), "--world", "lab", "--goal", "3", "2", "--output", str(out),
         "--plot", str(png), "--mcap", str(mcap)]
    )  # fmt: skip
    assert code == 0, output
    assert stdout.startswith("plan: ") and stdout.count("\n") == 1 and "expansions in" in stdout
    plan = Plan.load(out)
    assert np.hypot(plan.end_pose[0] - 3.0, plan.end_pose[1] - 2.0) <= 0.25
    assert plan.settings["map"] == "world lab" and plan.settings["primitives"] == 41
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from rosbags.highlevel import AnyReader

    with AnyReader([mcap]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        path_msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages() if c.topic == "/mplog/path"]
    assert types["/mplog/path"] == "nav_msgs/msg/Path" and types["/mplog/map"] == "nav_msgs/msg/OccupancyGrid"
    assert len(path_msgs[0].poses) == len(plan.poses())
    assert hashlib.sha256(library.read_bytes()).hexdigest() == before


def test_goal_heading_as_a_third_value_and_a_start_pose(tmp_path, library):
    out = tmp_path / "plan.json"
    code, _, output = _run(
        ["plan", "--library", str(library), "--world", "lab", "--start", "1", "-1", "-1.57",
         "--goal", "-3", "-2", "3.1", "--output", str(out)]
    )  # fmt: skip
    assert code == 0, output
    plan = Plan.load(out)
    assert plan.goal[2] == pytest.approx(3.1)
    np.testing.assert_allclose(plan.start, [1.0, -1.0, -1.57])
    assert abs((plan.end_pose[2] - 3.1 + np.pi) % (2 * np.pi) - np.pi) <= 0.35


def test_a_start_facing_a_box_inside_the_margin_is_planned_from(tmp_path, library):
    out = tmp_path / "plan.json"
    code, _, output = _run(
        ["plan", "--library", str(library), "--world", "lab", "--start", "3.65", "0", "0", "--goal", "2", "-2",
         "--output", str(out)]
    )  # fmt: skip
    assert code == 0, output  # 0.35 m from the box's face: the 0.33 m disk is clear, the 0.41 m margin is not
    plan = Plan.load(out)
    assert np.hypot(plan.end_pose[0] - 2.0, plan.end_pose[1] + 2.0) <= 0.25


def test_plan_on_a_map_file_with_a_primitives_file(tmp_path):
    yaml_path = tmp_path / "map.yaml"
    save_map(yaml_path, World.load("lab").occupancy_grid(0.05))
    prims = tmp_path / "primitives.json"
    save_primitives(prims, [arc(0.5, w) for w in (-1.0, -0.5, 0.0, 0.5, 1.0)] + [arc(0.0, 1.0), arc(0.0, -1.0)])
    out = tmp_path / "plan.json"
    code, _, output = _run(
        ["plan", "--library", str(prims), "--map", str(yaml_path), "--goal", "3", "-2", "--output", str(out)]
    )
    assert code == 0, output
    plan = Plan.load(out)
    assert np.hypot(plan.end_pose[0] - 3.0, plan.end_pose[1] + 2.0) <= 0.25
    assert plan.settings["map"] == str(yaml_path) and plan.settings["robot"] == "jackal"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--world", "lab", "--goal", "4.3", "0"], "goal (4.30, 0.00) is inside an obstacle"),
        (["--world", "lab", "--start", "3.8", "0", "0", "--goal", "2", "-2"], "start (3.80, 0.00) is in collision"),
        (["--world", "lab", "--goal", "3", "2", "x"], "unexpected arguments 'x'"),
        (["--world", "lab", "--goal", "3", "2", "--xy-tol", "1"], "no such option in '--xy-tol 1'"),
        (["--goal", "3", "2"], "give either --map MAP.yaml or --world NAME"),
        (["--world", "lab", "--goal", "3", "2", "--max-expansions", "3"], "within --max-expansions 3"),
        (["--world", "lab", "--goal", "3", "2", "--heuristic", "magic"], "unknown heuristic 'magic'"),
        (["--map", "missing.yaml", "--goal", "3", "2"], "missing.yaml: no such map file"),
        (["--world", "lab", "--goal", "30", "2"], "goal (30.00, 2.00) is off the map"),
        (["--world", "lab", "--start", "-20", "0", "0", "--goal", "3", "2"], "start (-20.00, 0.00) is off the map"),
        (["--world", "lab", "--goal", "3", "2", "--resolution", "0.0001"], "the map is too large for memory"),
    ],
)
def test_user_errors_are_one_line_and_exit_2(tmp_path, library, monkeypatch, capsys, args, message):
    monkeypatch.chdir(tmp_path)
    code, err = _run_main(["plan", "--library", str(library), *args], monkeypatch, capsys)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("mplog: error: ")
    assert message in err
    assert not (tmp_path / "plan.json").exists()


def test_a_library_that_is_not_one(tmp_path, monkeypatch, capsys):
    bogus = tmp_path / "plan.json"
    bogus.write_text('{"format": "mplog.plan", "version": 1}')
    code, err = _run_main(["plan", "--library", str(bogus), "--world", "lab", "--goal", "1", "1"], monkeypatch, capsys)
    assert code == 2 and "takes an mplog.library or mplog.primitives file" in err


def test_the_installed_command_prints_no_traceback(tmp_path, library):
    proc = subprocess.run(
        [sys.executable, "-m", "mplog", "plan", "--library", str(library), "--world", "lab", "--goal", "9", "9"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=HANG,
        env={"PYTHONPATH": str(REPO), "MPLOG_NO_PROGRESS": "1", "PATH": "/usr/bin:/bin"},
    )
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == (
        "mplog: error: goal (9.00, 9.00) is off the map, which covers x -5.15..5.15 and y -5.15..5.15 m"
    )


def test_a_saved_penalty_grid_steers_the_command_line_plan(tmp_path, library):
    from mplog.planning.penalty import PenaltyGrid

    penalty = PenaltyGrid.covering(World.load("lab").occupancy_grid(0.05))
    penalty.add_failure((1.5, 1.0), strength=5.0, radius=1.0)
    penalty_file = penalty.save(tmp_path / "penalty.json")
    plain, steered = tmp_path / "plain.json", tmp_path / "steered.json"
    common = ["plan", "--library", str(library), "--world", "lab", "--goal", "3", "2"]
    assert _run([*common, "--output", str(plain)])[0] == 0
    code, _, output = _run([*common, "--output", str(steered), "--penalty", str(penalty_file),
                            "--plot", str(tmp_path / "steered.png")])  # fmt: skip
    assert code == 0, output
    a, b = Plan.load(plain), Plan.load(steered)
    assert b.settings["penalty"] == str(penalty_file)
    near = lambda plan: np.hypot(plan.poses()[:, 0] - 1.5, plan.poses()[:, 1] - 1.0).min()  # noqa: E731
    assert near(a) < 0.3 < 0.6 < near(b)
