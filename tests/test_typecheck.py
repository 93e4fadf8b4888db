"""The package type-checks: mypy, configured in pyproject.toml ([tool.mypy]), finds nothing in mplog/.

CI runs the test suite, so this test is what keeps the type checker clean there. mypy's incremental cache
lives in the temporary folder (one per checkout), so a second run re-checks only what changed."""

from __future__ import annotations

import hashlib
import tempfile
from pathlib import Path

import pytest
from mypy import api  # in the test extra: a missing mypy fails here rather than skipping the check

pytestmark = pytest.mark.tooling

REPO = Path(__file__).resolve().parents[1]


def test_mypy_finds_no_errors_in_the_package(monkeypatch: pytest.MonkeyPatch) -> None:
    checkout = hashlib.sha256(str(REPO).encode()).hexdigest()[:12]
    cache = Path(tempfile.gettempdir()) / f"mplog-mypy-cache-{checkout}"
    monkeypatch.chdir(REPO)  # [tool.mypy] files = ["mplog"] is relative to the checkout
    report, errors, status = api.run(["--config-file", str(REPO / "pyproject.toml"), "--cache-dir", str(cache)])
    assert status == 0, f"mypy found problems:\n{report}{errors}"
    assert "Success: no issues found" in report
