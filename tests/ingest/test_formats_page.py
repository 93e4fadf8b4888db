"""The file formats page lists every top-level field of every versioned JSON document mplog writes.

Each document is made here as the commands make it (the experiments' from the committed reports), so a
field added to a document without a line on the page fails this test.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from mplog_cli import invoke

pytestmark = pytest.mark.tooling

REPO = Path(__file__).resolve().parents[2]
PAGE = REPO / "docs" / "formats.md"
COMMON = {"format", "version", "mplog_version"}


def documented() -> dict[str, set[str]]:
    """Per ``mplog.<kind>`` section, the field names its tables give (a row may name several, comma-separated)."""
    fields: dict[str, set[str]] = {}
    kinds: list[str] = []
    for line in PAGE.read_text().splitlines():
        if line.startswith("## "):
            kinds = re.findall(r"`(mplog\.[a-z_0-9-]+)`", line)
            for kind in kinds:
                fields.setdefault(kind, set())
        elif line.startswith("| `") and kinds:
            names = set(re.findall(r"`([a-z_0-9]+)`", line.split("|")[1]))
            for kind in kinds:
                fields[kind] |= names
    return fields


def check(doc: dict) -> None:
    kind = doc["format"]
    listed = documented()
    assert kind in listed, f"docs/formats.md has no section for {kind}"
    missing = set(doc) - COMMON - listed[kind]
    assert not missing, f"docs/formats.md does not list {sorted(missing)} of {kind}"


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("formats")
    assert invoke("library", "from-kinematics", "-o", folder / "library.json") == 0
    plan = (
        "plan",
        "--library",
        folder / "library.json",
        "--world",
        "lab",
        "--goal",
        "1.5",
        "0",
        "-o",
        folder / "plan.json",
    )
    assert invoke(*plan) == 0
    assert invoke("verify", folder / "plan.json", "-o", folder / "run.json") == 0
    return folder


@pytest.mark.parametrize("name", ["library.json", "plan.json", "run.json"])
def test_planning_and_verification_documents(planned, name):
    check(json.loads((planned / name).read_text()))


@pytest.mark.parametrize("name", ["summary.json", "primitives.json", "truth.json"])
def test_extraction_documents(extracted, name):
    out, _ = extracted
    check(json.loads((out / name).read_text()))


def test_the_penalty_grid_and_the_calibration(tmp_path):
    from mplog.planning.penalty import PenaltyGrid
    from mplog.world import World

    grid = PenaltyGrid.covering(World.load("lab").occupancy_grid(0.1))
    grid.add_failure((1.0, 1.0))
    check(json.loads(grid.save(tmp_path / "penalty.json").read_text()))
    check(json.loads((REPO / "data" / "calibration" / "jackal.json").read_text()))


@pytest.mark.parametrize(
    "report",
    [
        "table1/table1.json",
        "table1/onboard/table1.json",
        "suite/suite.json",
        "hard/hard.json",
        "hard-ablation/hard.json",
    ],
)
def test_the_committed_experiments(report):
    check(json.loads((REPO / "reports" / report).read_text()))


def test_the_hard_benchmarks_runs():
    runs = sorted((REPO / "reports" / "hard" / "runs").glob("*.json"))
    assert runs
    check(json.loads(runs[0].read_text()))
