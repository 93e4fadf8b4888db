"""The plan file (mplog.plan): round trip, schedule, and one-line errors for bad files."""

from __future__ import annotations

import json

import numpy as np
import pytest
from planning_helpers import arc_library, empty_grid

from mplog.errors import InputError
from mplog.planning.astar import MotionPlanner
from mplog.planning.costmap import Costmap
from mplog.planning.plan import Plan


@pytest.fixture(scope="module")
def plan() -> Plan:
    cm = Costmap.from_grid(empty_grid(size=6.0, origin=(-3.0, -3.0)), 0.3)
    return MotionPlanner(arc_library(), cm).plan((-1.0, -1.0, 0.0), (1.5, 1.0, np.pi / 2))


def test_round_trip_keeps_every_field(tmp_path, plan):
    again = Plan.load(plan.save(tmp_path / "plan.json"))
    assert again.goal == plan.goal and again.cost == plan.cost and again.expansions == plan.expansions
    assert again.settings == plan.settings
    np.testing.assert_array_equal(again.poses(), plan.poses())
    np.testing.assert_array_equal(again.schedule(), plan.schedule())
    assert [s.cluster_id for s in again.steps] == [s.cluster_id for s in plan.steps]
    doc = json.loads((tmp_path / "plan.json").read_text())
    assert doc["format"] == "mplog.plan" and doc["version"] == 1
    assert doc["length"] == pytest.approx(plan.length) and doc["expected_duration"] == pytest.approx(plan.duration)


def test_schedule_and_times_line_up_with_the_poses(plan):
    schedule = plan.schedule()
    assert schedule.shape == (5 * len(plan.steps), 3)
    assert plan.times()[-1] == pytest.approx(schedule[:, 2].sum()) == pytest.approx(plan.duration)
    assert len(plan.times()) == len(plan.poses())


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{not json", "not valid JSON"),
        (json.dumps({"format": "mplog.library", "version": 1}), "is a mplog.library file, expected mplog.plan"),
        (json.dumps({"format": "mplog.plan", "version": 9}), "newer than this mplog reads"),
        (json.dumps({"format": "mplog.plan", "version": 1, "start": [0, 0, 0]}), "malformed mplog.plan"),
    ],
)
def test_bad_plan_files_are_one_line_errors(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(InputError, match=message):
        Plan.load(path)
