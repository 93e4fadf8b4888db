"""The README and the manual: they build, their links resolve, their examples load, and they point at
nothing a user does not have."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest
from hang import HANG

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from mplog.robot import Robot
from mplog.world import World

pytestmark = pytest.mark.tooling

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
DOCS = REPO / "docs"
INTERNAL = re.compile(r"\.\./shared|DESIGN\.md|[Ii]ssue #?\d+")


def _user_texts() -> list[Path]:
    return [README, *sorted(DOCS.glob("*.md"))]


def test_the_readme_is_short_and_its_links_resolve() -> None:
    text = README.read_text()
    assert len(text.encode()) <= 10 * 1024, "the README holds what a newcomer needs; the manual lives in docs/"
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text):
        if "://" not in target:
            assert (REPO / target).exists(), f"README links to {target}, which does not exist"


def test_ci_runs_the_readme_test_command() -> None:
    blocks = re.findall(r"```bash\n(.*?)\n```", README.read_text(), flags=re.S)
    test_command = next(b for b in blocks if b.rstrip().endswith("pytest"))
    assert test_command.strip() in (REPO / ".ci" / "run").read_text()


@pytest.mark.parametrize("page", _user_texts(), ids=lambda p: p.name)
def test_user_texts_point_at_nothing_users_lack(page: Path) -> None:
    found = INTERNAL.findall(page.read_text())
    assert not found, f"{page.name} refers to {found}: users have neither the design notes nor the issue tracker"


def test_the_getting_started_examples_load() -> None:
    blocks = re.findall(r"```toml\n(.*?)\n```", (DOCS / "getting-started.md").read_text(), flags=re.S)
    robots = [tomllib.loads(b) for b in blocks if "[kinematics]" in b]
    worlds = [tomllib.loads(b) for b in blocks if "[room]" in b]
    assert robots and worlds
    for doc in robots:
        assert Robot.from_dict(doc).wheel_radius > 0
    for doc in worlds:
        world = World.from_dict(doc)
        assert world.boxes and world.cylinders


@pytest.mark.skipif(
    importlib.util.find_spec("mkdocs") is None, reason="mkdocs is not installed (pip install -e '.[docs]')"
)
def test_the_manual_builds_strictly(tmp_path: Path) -> None:
    """`mkdocs build --strict` fails on a broken link, a page missing from the nav or a bad API reference."""
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=REPO,
        capture_output=True,
        text=True,
        env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin"},
        timeout=HANG,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert (tmp_path / "site" / "api" / "index.html").read_text().count("SkidSteerSim") > 0
