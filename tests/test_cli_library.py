import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from mplog.cli import app
from mplog.primitives.library import Library
from mplog.primitives.primitive import save_primitives
from mplog.sim.teleop_primitives import synthetic_teleop_primitives

runner = CliRunner()


@pytest.fixture
def logs(tmp_path):
    """Two primitives.json files, as extraction writes them beside each log."""
    save_primitives(tmp_path / "a" / "primitives.json", synthetic_teleop_primitives(200.0, seed=0), {"bag": "a.mcap"})
    save_primitives(tmp_path / "b" / "primitives.json", synthetic_teleop_primitives(60.0, seed=1), {"bag": "b.mcap"})
    return tmp_path


def _ok(args):
    result = runner.invoke(app, [str(a) for a in args])
    assert result.exit_code == 0, result.output
    return result.output


def test_cluster_then_update_then_show_and_plot(logs):
    out = _ok(["cluster", logs / "a" / "primitives.json", "--clusters", "40"])
    assert "clusters (exact affinity propagation" in out and "converged" in out and "distance max" in out
    library = Library.load(logs / "a" / "library.json")
    assert 32 <= len(library) <= 48
    assert library.provenance["sources"][0]["bag"] == "a.mcap"
    assert library.provenance["sources"][0]["end_time"] > library.provenance["sources"][0]["start_time"]
    assert library.settings["clusters"] == 40 and library.robot.name == "jackal"
    library.vote(0, 2)
    library.save(logs / "a" / "voted.json")
    out = _ok(["cluster", "--update", logs / "a" / "voted.json", logs / "b" / "primitives.json"])
    updated = Library.load(logs / "b" / "library.json")
    assert updated.cluster(0).votes == 2 and "joined existing clusters" in out
    assert [s["bag"] for s in updated.provenance["sources"]] == ["a.mcap", "b.mcap"]
    out = _ok(["library", "show", logs / "b" / "library.json", "--plot", logs / "lib.png"])
    assert "enabled" in out and f"{len(updated)} clusters" in out.splitlines()[-1]
    png = (logs / "lib.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    import matplotlib.image

    image = matplotlib.image.imread(logs / "lib.png")
    assert image.shape[0] > 500 and image.shape[1] > 500
    colours = np.unique((image[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 50, "the plot draws paths in many colours, not a blank figure"


def test_scales_and_method_reach_the_library(logs):
    _ok(["cluster", logs / "a" / "primitives.json", "-o", logs / "s.json", "--scale", "xy=0.05", "--method", "exact"])
    library = Library.load(logs / "s.json")
    assert library.settings["scales"]["xy"] == 0.05 and library.settings["method"] == "exact"


def test_from_kinematics_and_export(tmp_path):
    out = _ok(["library", "from-kinematics", "-o", tmp_path / "d.json", "--speeds", "0,0.5", "--turn-rates", "-1,0,1"])
    assert out.startswith("5 control-sampled primitives")
    out = _ok(["library", "export", tmp_path / "d.json", "--format", "nav2", "-o", tmp_path / "d.lattice.json"])
    assert "5 exemplars x 16 headings = 80 nav2 primitives" in out and "largest snapping error" in out
    assert json.loads((tmp_path / "d.lattice.json").read_text())["lattice_metadata"]["number_of_trajectories"] == 80
    out = _ok(["library", "export", tmp_path / "d.json", "--format", "sbpl", "-o", tmp_path / "d.mprim"])
    assert "80 sbpl primitives" in out


def _mplog(*args, cwd):
    """``python -m mplog ...`` in a fresh process, the way a user runs it (errors go through main())."""
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    cmd = [sys.executable, "-m", "mplog", *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, env=env, check=False)


def test_user_errors_are_one_line_and_inputs_are_not_overwritten(logs):
    _ok(["cluster", logs / "a" / "primitives.json"])
    before = (logs / "a" / "library.json").read_bytes()
    done = _mplog("cluster", "--update", "a/library.json", "a/primitives.json", cwd=logs)
    assert done.returncode == 2 and "never overwrites its inputs" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert (logs / "a" / "library.json").read_bytes() == before
    done = _mplog("library", "show", "a/primitives.json", cwd=logs)
    assert done.returncode == 2 and "expected mplog.library" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
