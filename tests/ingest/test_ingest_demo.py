"""``mplog demo``: synthesize, extract into a library, plan, verify under a fault, report on a degraded log."""

from __future__ import annotations

import json

import pytest


@pytest.mark.slow
def test_demo_synthesizes_extracts_and_plans(tmp_path, mplog):
    code, stdout, _ = mplog("demo", "--duration", "30", "--output", tmp_path / "demo")
    assert code == 0
    folder = tmp_path / "demo" / "extract"
    assert {"trajectory.tum", "map.yaml", "map.pgm", "summary.json", "results.mcap", "library.json"} <= {
        p.name for p in folder.iterdir()
    }
    assert "2. extracted healthy.mcap" in stdout and "3. planned" in stdout
    plan = json.loads((tmp_path / "demo" / "plan.json").read_text())
    assert plan["format"] == "mplog.plan" and plan["steps"]
    assert (tmp_path / "demo" / "plan.png").stat().st_size > 10_000
    assert "4. verifying the plan in DART" in stdout and "left_speed_cap=5" in stdout
    verify = tmp_path / "demo" / "verify"
    assert {"verify_healthy.json", "verify_fault.json", "navigate.json", "navigate.mcap"} <= {
        p.name for p in verify.iterdir()
    }
    assert "5. synthesized a log under left_speed_cap=5" in stdout
    report = tmp_path / "demo" / "report"
    assert {"report.md", "report.json", "wheels.png", "twist.png"} <= {p.name for p in report.iterdir()}
    assert str(report / "report.md") in stdout
