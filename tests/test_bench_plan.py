"""``mplog bench plan``: the workloads it builds, and that it runs and reports (speed targets live in the bench)."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from mplog.cli import app
from mplog.io.jsonfile import read_document
from mplog.planning.benchmark import kinematic_library, strewn_world


@pytest.mark.parametrize("size", [10, 40, 160])
def test_kinematic_libraries_have_the_sizes_they_promise(size):
    pairs = kinematic_library(size)
    assert len(pairs) == size and [i for i, _ in pairs] == list(range(size))
    ends = np.array([p.end_pose for _, p in pairs])
    assert np.any(ends[:, 2] > 0.1) and np.any(ends[:, 2] < -0.1)  # turns both ways


def test_strewn_worlds_are_seeded_and_as_dense_as_the_lab():
    a, b = strewn_world(20.0, seed=3), strewn_world(20.0, seed=3)
    assert a == b
    assert len(a.boxes) - 4 + len(a.cylinders) == 40  # four walls, one obstacle per 10 m2
    assert strewn_world(20.0, seed=4) != a


@pytest.mark.slow
def test_bench_plan_runs_and_writes_its_figures(tmp_path):
    out = tmp_path / "bench.json"
    result = CliRunner().invoke(app, ["bench", "plan", "--repeats", "1", "--output", str(out)])
    assert result.exit_code == 0, result.output
    lines = result.stdout.strip().splitlines()
    assert lines[0].startswith("library: designed (forward kinematics")
    assert any(line.startswith("lab (0,0) -> (3,2)") for line in lines)
    assert lines[-1].startswith("MP A*: lab goals") and "replanning from each of" in lines[-1]
    doc = read_document(out, "bench_plan", 1)
    assert [r["primitives"] for r in doc["library_sizes"]] == [10, 40, 160]
    assert [r["map_side"] for r in doc["map_sizes"]] == pytest.approx([10.2, 20.2, 50.2])  # walls 0.1 m thick
