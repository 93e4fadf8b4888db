"""mplog bench fleet: the loop and the Dask engine extract the same logs, and the summary says what each cost."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mplog.bench.fleet import FleetTiming, summarize


def test_the_summary_is_speed_up_over_one_worker_and_overhead_over_the_loop() -> None:
    timings = [
        FleetTiming("loop", 1, 10.0, 9.0, 0),
        FleetTiming("dask, 1 workers", 1, 12.0, 9.5, 0),
        FleetTiming("dask, 2 workers", 2, 6.5, 9.8, 0),
        FleetTiming("loop", 1, 11.0, 9.0, 0),
        FleetTiming("dask, 1 workers", 1, 14.0, 9.5, 0),
        FleetTiming("dask, 2 workers", 2, 7.5, 9.8, 0),
    ]
    summary = summarize(timings)
    assert summary["median_wall"] == {"loop": 10.5, "dask, 1 workers": 13.0, "dask, 2 workers": 7.0}
    assert summary["speedup_over_1_worker"] == pytest.approx({"dask, 1 workers": 1.0, "dask, 2 workers": 13 / 7})
    assert summary["overhead_of_1_worker_over_loop"] == pytest.approx(13.0 / 10.5 - 1)


@pytest.mark.slow
def test_bench_fleet_extracts_every_log_each_way(tmp_path: Path, mplog) -> None:
    """A synthesized fleet of 4 short logs (1 robot, 4 days): the loop and one worker process all of them."""
    out = tmp_path / "bench.json"
    code, stdout, err = mplog(
        "bench", "fleet", "--robots", "1", "--days", "4", "--duration", "2", "--workers", "1", "--output", out
    )
    assert code == 0, err
    doc = json.loads(out.read_text())
    assert doc["logs"] == 4 and [t["how"] for t in doc["timings"]] == ["loop", "dask, 1 workers"]
    assert all(t["failed"] == 0 and t["task_cpu"] > 0 for t in doc["timings"])
    assert "engine overhead over the loop" in stdout
