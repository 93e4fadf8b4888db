"""The whole chain on a real robot's recording (the docs' first tutorial): a Neato Botvac's bag through extract,
cluster, plan on its own extracted map, verify and navigate in DART on that map with that robot, and report.

Uses ../shared/realdata (the realdata fixture); skipped where it is absent."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.ndimage import distance_transform_edt, label

from mplog.io.map_files import load_map
from mplog.primitives.library import Library

INPUTS = ("--pose-topic", "/odom", "--scan-topic", "/scan", "--robot", "neato")
KINDS = {
    "neato_square": {"forward", "turn on the spot", "arc"},
    "neato_teleop": {"forward", "reverse", "turn on the spot", "arc"},
}
"""The motions each log holds (its commands): the library's clusters must cover every one."""


def _kind(v: float, w: float) -> str:
    if abs(w) < 0.1:
        return "forward" if v > 0 else "reverse"
    return "turn on the spot" if abs(v) < 0.05 else "arc"


def _goal(map_yaml: Path, start: list[float]) -> tuple[float, float]:
    """The most open free cell 1.5 to 3 m from the start that the start reaches through free space."""
    grid = load_map(map_yaml)
    clearance = distance_transform_edt(grid.data == 0) * grid.resolution  # from occupied and unknown cells
    reachable, _ = label((grid.data == 0) & (clearance > 0.35))
    row, col = grid.cell_of(np.array(start[:2]))
    centres = grid.cell_centers()
    distance = np.hypot(centres[..., 0] - start[0], centres[..., 1] - start[1])
    candidates = (reachable == reachable[row, col]) & (distance > 1.5) & (distance < 3.0)
    best = np.unravel_index(np.argmax(np.where(candidates, clearance, -1.0)), clearance.shape)
    return float(centres[best][0]), float(centres[best][1])


@pytest.mark.parametrize("recording", ["neato_square", "neato_teleop"])
def test_a_real_recording_goes_through_the_whole_chain(recording, realdata, tmp_path, mplog):
    bag = realdata / recording
    if not bag.is_dir():
        pytest.skip(f"{bag} is absent")
    out = tmp_path / "extract"
    code, stdout, stderr = mplog("extract", bag, "--output", out, *INPUTS)
    assert code == 0, stderr
    summary = json.loads((out / "summary.json").read_text())
    mp = summary["primitives"]
    assert mp["per_10_seconds_moving"] >= 2.0 and mp["dropped"] == {}
    assert summary["commands"]["timing"]["timing"] in ("held", "timeout")
    assert summary["robot"]["name"] == "neato" and not summary["robot"]["assumed"]
    assert summary["limits"]["linear"]["reached"] == pytest.approx(0.3, abs=0.05), "a Neato's driver caps it at 0.3"
    library = Library.load(out / "library.json")
    assert library.robot.drive == "differential"
    covered = {_kind(*c.exemplar.commands.mean(axis=0)) for c in library.clusters}
    assert KINDS[recording] <= covered

    start = summary["trajectory"]["start_pose"]
    goal = _goal(out / "map.yaml", start)
    plan, where = tmp_path / "plan.json", ["--start", *map(str, start), "--goal", *map(str, goal)]
    code, stdout, stderr = mplog(
        "plan", "--library", out / "library.json", "--map", out / "map.yaml", *where, "-o", plan
    )
    assert code == 0, stderr
    world = str(out / "map.yaml")
    code, stdout, stderr = mplog("verify", plan, "--world", world, "-o", tmp_path / "verify.json")
    assert code == 0 and "occupied cells are static obstacles" in stderr, stderr
    verified = json.loads((tmp_path / "verify.json").read_text())
    assert verified["robot"] == "neato"
    run = tmp_path / "run.json"
    code, stdout, stderr = mplog(
        "navigate", "--library", out / "library.json", "--world", world, *where, "--time-limit", "40", "-o", run
    )
    assert code == 0, stderr
    assert json.loads(run.read_text())["summary"]["success"], stdout

    code, stdout, stderr = mplog(
        "report", out, "--robot", "neato", "--output", tmp_path / "report", "--bootstrap", "20"
    )
    assert code == 0, stderr
    report = json.loads((tmp_path / "report" / "report.json").read_text())
    assert report["limits"]["linear"]["reached"] == pytest.approx(0.3, abs=0.05) and not report["robot_assumed"]
