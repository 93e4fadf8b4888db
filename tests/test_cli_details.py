"""Small things a new user trips over: unknown space, overwriting a library, where a folder's bag is, plan.mcap's
clock, empty channels, '1 cluster'."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mplog.grid import UNKNOWN, OccupancyGrid
from mplog.io.bag import open_bag
from mplog.io.map_files import save_map


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> Path:
    from mplog_cli import invoke

    path = tmp_path_factory.mktemp("lib") / "designed.json"
    assert invoke("library", "from-kinematics", "--output", path) == 0
    return path


def test_a_goal_in_unknown_space_says_unknown_and_how_to_plan_there(mplog, library, tmp_path):
    data = np.zeros((120, 120), dtype=np.int8)
    data[:, 80:] = UNKNOWN  # x beyond 1 m unexplored
    save_map(tmp_path / "map.yaml", OccupancyGrid(data, 0.05, (-3.0, -3.0)))
    args = ["plan", "--library", library, "--map", tmp_path / "map.yaml", "--goal", "2", "0", "-o", tmp_path / "p.json"]
    code, _, err = mplog(*args)
    assert code == 2 and err.count("\n") == 1
    assert "goal (2.00, 0.00) is in unknown space" in err and "pass --unknown free" in err
    assert "obstacle" not in err
    code, _, err = mplog(*args, "--unknown", "free")
    assert code == 0, err


def test_plan_mcap_is_stamped_from_when_it_was_planned(mplog, library, tmp_path):
    mcap = tmp_path / "plan.mcap"
    code, _, err = mplog(
        "plan", "--library", library, "--world", "lab", "--goal", "1", "0", "-o", tmp_path / "p.json", "--mcap", mcap
    )
    assert code == 0, err
    with open_bag(mcap) as bag:
        assert bag.start_time > 1.6e9, "after 2020, not 1970"


def test_a_replay_log_has_no_empty_channels(mplog, library, tmp_path):
    plan, log = tmp_path / "p.json", tmp_path / "verify.mcap"
    assert mplog("plan", "--library", library, "--world", "lab", "--goal", "1", "0", "-o", plan)[0] == 0
    code, _, err = mplog("verify", plan, "-o", tmp_path / "run.json", "--mcap", log)
    assert code == 0, err
    with open_bag(log) as bag:
        counts = {t.name: t.count for t in bag.topics.values()}
    assert all(n > 0 for n in counts.values()), counts
    assert "/cmd_vel" in counts and "/ground_truth" in counts


def test_cluster_never_overwrites_the_library_beside_its_primitives_unasked(mplog, tmp_path):
    from planning_helpers import arc

    from mplog.primitives.primitive import save_primitives

    prims = tmp_path / "primitives.json"
    save_primitives(prims, [arc(0.5, 0.0), arc(0.5, 0.01), arc(0.5, -0.01)])
    code, out, err = mplog("cluster", prims, "--clusters", "1")
    assert code == 0, err
    assert "3 MPs -> 1 cluster (" in out, out
    before = (tmp_path / "library.json").read_bytes()
    code, _, err = mplog("cluster", prims, "--seed", "4")
    assert code == 2 and "library.json already exists" in err and "-o" in err
    assert (tmp_path / "library.json").read_bytes() == before
    code, _, err = mplog("cluster", prims, "-o", tmp_path / "library.json")
    assert code == 0, err


def test_the_extract_folder_names_its_bag_absolutely(mplog, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert mplog("synth", "--duration", "16", "--azimuth-step", "2", "-o", "log.mcap")[0] == 0
    code, _, err = mplog("extract", "log.mcap", "-o", "ex")
    assert code == 0, err
    summary = json.loads((tmp_path / "ex" / "summary.json").read_text())
    assert summary["bag"] == str(tmp_path / "log.mcap")
    monkeypatch.chdir("/")
    code, _, err = mplog("report", tmp_path / "ex", "-o", tmp_path / "rep", "--bootstrap", "10")
    assert code == 0, err
    assert (tmp_path / "rep" / "report.html").is_file()
