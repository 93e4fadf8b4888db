"""``mplog demo`` now extracts the log it synthesized."""

from __future__ import annotations


def test_demo_synthesizes_and_extracts(tmp_path, mplog):
    code, stdout, _ = mplog("demo", "--duration", "3", "--output", tmp_path / "demo")
    assert code == 0
    folder = tmp_path / "demo" / "extract"
    assert {"trajectory.tum", "map.yaml", "map.pgm", "summary.json", "results.mcap"} <= {
        p.name for p in folder.iterdir()
    }
    assert "2. extracted healthy.mcap" in stdout and "mplog eval" in stdout
