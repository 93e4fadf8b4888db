"""The shared run-result format: headline numbers, the file round trip, bad files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mplog.errors import InputError
from mplog.sim.faults import Faults
from mplog.sim.run_result import RunResult, WheelSpeeds
from mplog.timeseries import Commands, Trajectory


def _run(end_x: float = 2.9, **kw) -> RunResult:
    t = np.linspace(0.0, 4.0, 5)
    poses = np.column_stack([np.linspace(0.0, end_x, 5), np.zeros(5), np.zeros(5)])
    wheels = WheelSpeeds(t, np.full((5, 4), 5.0), np.full((5, 4), 4.5))
    return RunResult(
        planner="mp",
        world="lab",
        robot="jackal",
        start=(0.0, 0.0, 0.0),
        goal=(3.0, 0.0),
        trajectory=Trajectory(t, poses),
        commands=Commands(t, np.full(5, 0.5), np.zeros(5)),
        wheels=wheels,
        faults=Faults(left_speed_cap=5.0),
        seed=3,
        time_limit=20.0,
        end_reason="goal reached",
        details={"votes": [{"cluster": 1, "delta": 1}]},
        **kw,
    )


def test_headline_numbers() -> None:
    run = _run()
    assert run.path_length == pytest.approx(2.9)
    assert run.run_time == pytest.approx(4.0)
    assert run.distance_to_goal == pytest.approx(0.1)
    assert run.success
    assert not _run(end_x=2.7).success  # 0.3 m off, tolerance 0.25 m
    assert _run(end_x=2.7, xy_tolerance=0.35).success
    assert "reached (3, 0)" in run.describe()


def test_file_round_trip(tmp_path) -> None:
    run = _run(estimate=Trajectory(np.array([0.0, 1.0]), np.zeros((2, 3))))
    path = run.save(tmp_path / "run.json")
    doc = json.loads(path.read_text())
    assert doc["format"] == "mplog.run" and doc["version"] == 1
    assert doc["summary"]["success"] is True
    back = RunResult.load(path)
    assert back.faults == run.faults
    assert back.time_limit == 20.0 and back.seed == 3 and back.end_reason == "goal reached"
    np.testing.assert_array_equal(back.trajectory.poses, run.trajectory.poses)
    np.testing.assert_array_equal(back.wheels.actual, run.wheels.actual)
    np.testing.assert_array_equal(back.commands.v, run.commands.v)
    assert back.estimate is not None and len(back.estimate) == 2
    assert back.details == run.details
    np.testing.assert_allclose(WheelSpeeds.per_side(back.wheels.commanded), 5.0)


def test_malformed_files_are_one_line_errors(tmp_path) -> None:
    path = _run().save(tmp_path / "run.json")
    doc = json.loads(path.read_text())
    del doc["trajectory"]
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=r"malformed mplog\.run"):
        RunResult.load(path)
    doc = json.loads(_run().save(tmp_path / "run2.json").read_text())
    doc["trajectory"]["poses"][1][0] = None
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match="non-finite"):
        RunResult.load(path)
    with pytest.raises(InputError, match="no such file"):
        RunResult.load(tmp_path / "missing.json")
