"""The tools around adaptation: the demo step, the threshold measurement and the navigation benchmark."""

from __future__ import annotations

import re

import numpy as np
from adapt_helpers import observed_library
from typer.testing import CliRunner

from mplog.adapt.demo import verify_under_fault
from mplog.bench.consistency import measure_errors
from mplog.bench.navigate import benchmark_navigate, primitive_duration, replan_times
from mplog.cli import app
from mplog.sim.faults import Faults
from mplog.sim.run_result import RunResult
from mplog.world import World


def test_demo_step_writes_verifications_and_an_adapted_run(tmp_path) -> None:
    library = observed_library()
    lines = verify_under_fault(library, World.load("open"), tmp_path, (2.5, 1.0), Faults(right_speed_cap=3.0))
    assert len(lines) == 4 and "outside 0.25 m" in lines[2]
    # The healthy replay: measured 0.276 m from the goal (0.126 under DART's friction), just outside the
    # 0.25 m tolerance: its first step starts from rest while its primitive was observed rolling, and the
    # start is slower now that the rear motors' torque limits it (once accelerating has moved the load onto
    # them), which leaves the open-loop replay 3 cm and 0.03 rad behind for the rest of the way.
    healthy_miss = float(re.search(r"([0-9.]+) m from the goal", lines[1]).group(1))
    faulty_miss = float(re.search(r"([0-9.]+) m from the goal", lines[2]).group(1))
    assert "5 consistent" in lines[1] and healthy_miss < 0.3 and faulty_miss > 2 * healthy_miss
    assert lines[3].startswith("mp: reached")
    for name in ("plan.json", "verify_healthy.png", "verify_fault.json", "navigate.mcap", "library_adapted.json"):
        assert (tmp_path / name).is_file(), name
    assert RunResult.load(tmp_path / "navigate.json").success
    assert len(library) == 12  # the caller's library is left as it was


def test_measured_errors_of_a_healthy_library_are_small(tmp_path) -> None:
    errors = measure_errors(observed_library(), World.load("open"), pairs=3, seed=2)
    assert errors.plans == 3 and len(errors.xy) == len(errors.yaw) == len(errors.first) > 3
    assert errors.first.sum() == 3
    xy, yaw = errors.percentile(99)
    assert 0 < xy < 0.1 and 0 < yaw < 0.2
    assert np.isfinite(errors.percentile(50, "first")[0])


def test_benchmark_navigate_times_a_run() -> None:
    library = observed_library()
    (timing,) = benchmark_navigate(library, World.load("open"), ["right capped"], [(2.5, 1.0)])
    assert timing.run.success and timing.wall > 0 and timing.real_time_factor > 0
    # Speed (real-time factor, replanning against a primitive's second) is the bench's verdict (wall clock).
    replan_max, replan_median = replan_times(timing)
    assert 0 < replan_median <= replan_max and primitive_duration(library) == 1.0


def test_bench_consistency_prints_thresholds(tmp_path) -> None:
    lib = observed_library().save(tmp_path / "lib.json")
    args = ["bench", "consistency", "--library", str(lib), "--worlds", "open", "--pairs", "2"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "consistency: 99th percentile" in result.stdout and "thresholds" in result.stdout
