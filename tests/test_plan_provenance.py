"""Plans record what they were planned on; verify replays there or refuses; runs record what they ran on;
--fail-on-miss gives scripts an exit code."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mplog.planning.plan import Plan
from mplog.provenance import content_hash
from mplog.world import World


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> Path:
    """A plan made in the open world (the issue's case: verify used to replay it in the lab)."""
    from mplog_cli import invoke

    folder = tmp_path_factory.mktemp("plan")
    assert invoke("library", "from-kinematics", "-o", folder / "lib.json") == 0
    args = ["plan", "--library", folder / "lib.json", "--world", "open", "--goal", "3", "2", "-o", folder / "plan.json"]
    assert invoke(*args) == 0
    return folder


def test_the_plan_records_world_robot_and_library_with_hashes(planned):
    on = Plan.load(planned / "plan.json").planned_on
    assert on["world"]["name"] == "open" and on["world"]["sha256"] == content_hash(World.load("open").to_dict())
    assert on["map"] is None and on["robot"]["name"] == "jackal"
    assert on["library"]["path"] == str((planned / "lib.json").resolve()) and len(on["library"]["sha256"]) == 64


def test_verify_replays_in_the_planned_world_and_the_run_says_so(mplog, planned):
    code, _, err = mplog("verify", planned / "plan.json", "-o", planned / "run.json")
    assert code == 0, err
    run = json.loads((planned / "run.json").read_text())
    assert run["world"] == "open" and run["inputs"]["world"]["name"] == "open"
    assert (
        run["inputs"]["plan"]["library"]["sha256"] == Plan.load(planned / "plan.json").planned_on["library"]["sha256"]
    )
    assert "description" not in run["inputs"]["world"]


def test_verify_refuses_another_world_in_one_line(mplog, planned):
    code, _, err = mplog("verify", planned / "plan.json", "--world", "lab", "-o", planned / "lab.json")
    assert code == 2 and err.count("\n") == 1
    assert "--world lab is not the world" in err and "(open, sha256" in err
    assert not (planned / "lab.json").exists()
    code, _, err = mplog("verify", planned / "plan.json", "--world", "open", "-o", planned / "same.json")
    assert code == 0, err


def test_a_changed_world_file_of_the_same_name_is_refused(mplog, planned, tmp_path):
    from mplog.resources import resolve_description

    text = Path(resolve_description("open", "worlds")).read_text()
    moved = tmp_path / "open.toml"
    moved.write_text(text)
    assert mplog("verify", planned / "plan.json", "--world", moved, "-o", tmp_path / "a.json")[0] == 0
    moved.write_text(text + "\n[[cylinder]]\ncenter = [1.0, 1.0]\nradius = 0.2\nheight = 1.0\n")
    code, _, err = mplog("verify", planned / "plan.json", "--world", moved, "-o", tmp_path / "b.json")
    assert code == 2 and "is not the world" in err


def test_a_plan_on_a_map_needs_a_world_named(mplog, planned, tmp_path):
    from mplog.io.map_files import save_map

    save_map(tmp_path / "map.yaml", World.load("lab").occupancy_grid(0.05))
    plan = tmp_path / "plan.json"
    code, _, err = mplog(
        "plan", "--library", planned / "lib.json", "--map", tmp_path / "map.yaml", "--goal", "1", "0", "-o", plan
    )
    assert code == 0, err
    assert Plan.load(plan).planned_on["map"]["path"] == str((tmp_path / "map.yaml").resolve())
    code, _, err = mplog("verify", plan, "-o", tmp_path / "run.json")
    assert code == 2 and "was planned on the map" in err and "give --world" in err
    assert mplog("verify", plan, "--world", "lab", "-o", tmp_path / "run.json")[0] == 0


def test_fail_on_miss_exits_1_on_a_miss_and_0_on_success(mplog, planned):
    args = ["verify", planned / "plan.json", "-o", planned / "miss.json", "--fail-on-miss"]
    code, out, _ = mplog(*args, "--fault", "left_speed_cap=1")
    assert code == 1 and "outside" in out
    code, out, _ = mplog(*args[:-1], "--fault", "left_speed_cap=1")
    assert code == 0, "without the flag a miss is still exit 0"
    code, out, _ = mplog(*args, "--xy-tolerance", "2")
    assert code == 0 and "within 2 m" in out


def test_navigate_fail_on_miss(mplog, planned):
    args = ["navigate", "--library", planned / "lib.json", "--world", "open", "--goal", "3", "0"]
    code, _, err = mplog(*args, "--time-limit", "1", "-o", planned / "nav.json", "--fail-on-miss")
    assert code == 1, err
    run = json.loads((planned / "nav.json").read_text())
    assert run["inputs"]["library"]["path"] == str((planned / "lib.json").resolve())
    assert run["inputs"]["world"]["name"] == "open"
