"""The beta penalty grid: its shape, its file, and that a penalty steers the plan around a failure."""

from __future__ import annotations

import json

import numpy as np
import pytest
from planning_helpers import arc_library, densify, empty_grid

from mplog.errors import InputError
from mplog.planning.astar import MotionPlanner
from mplog.planning.costmap import Costmap
from mplog.planning.penalty import PenaltyGrid


def test_a_failure_weighs_most_where_it_happened_and_fades_with_distance():
    pg = PenaltyGrid.covering(empty_grid(size=4.0, origin=(-2.0, -2.0)), resolution=0.1)
    pg.add_failure((0.05, 0.05), strength=2.0, radius=1.0)
    along = pg.value_at(np.column_stack([np.linspace(0.05, 1.5, 30), np.full(30, 0.05)]))
    assert along[0] == pytest.approx(2.0)
    assert np.all(np.diff(along) <= 0) and along[-1] == 0.0
    assert pg.value_at([0.55, 0.05]) == pytest.approx(1.0)
    assert pg.value_at([50.0, 0.0]) == 0.0  # off the grid


def test_failures_add_up():
    pg = PenaltyGrid.covering(empty_grid(size=4.0, origin=(-2.0, -2.0)))
    pg.add_failure((0.05, 0.05), strength=1.0)
    pg.add_failure((0.05, 0.05), strength=1.0)
    assert pg.value_at([0.05, 0.05]) == pytest.approx(2.0)
    assert len(pg.failures) == 2


@pytest.mark.parametrize("origin", [(-2.0, -2.0), (-0.73, 0.41), (-5.0, -4.0)])
def test_the_padded_copy_the_planner_reads_equals_value_at_everywhere_on_the_map(origin):
    """A penalty grid shifted against the map, smaller or larger than it: the flat lookup gives ``value_at``."""
    pg = PenaltyGrid(0.1, origin, (30, 45) if origin != (-5.0, -4.0) else (90, 100))
    pg.add_failure((0.0, 0.3), strength=1.5, radius=0.8)
    pg.add_failure((1.1, -0.9))
    extent = (-2.0, 2.0, -1.5, 1.5)
    values, width, r0, c0 = pg.padded_over(extent)
    rng = np.random.default_rng(0)
    xy = np.vstack([rng.uniform((extent[0], extent[2]), (extent[1], extent[3]), (4000, 2)), [[-2.0, -1.5]],
                    [[np.nextafter(2.0, 0), np.nextafter(1.5, 0)]]])  # fmt: skip
    rows = np.floor((xy[:, 1] - pg.origin[1]) / pg.resolution).astype(np.int64) + r0
    cols = np.floor((xy[:, 0] - pg.origin[0]) / pg.resolution).astype(np.int64) + c0
    np.testing.assert_array_equal(values[rows * width + cols], pg.value_at(xy))


def test_save_and_load_give_the_same_grid(tmp_path):
    pg = PenaltyGrid.covering(empty_grid(size=4.0, origin=(-2.0, -2.0)))
    pg.add_failure((0.3, -0.2), strength=1.5, radius=0.8)
    pg.add_failure((-1.0, 1.0))
    path = pg.save(tmp_path / "penalty.json")
    again = PenaltyGrid.load(path)
    np.testing.assert_array_equal(again.values, pg.values)
    assert again.failures == pg.failures and again.origin == pg.origin and again.shape == pg.shape


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ({"format": "mplog.plan", "version": 1}, "is a mplog.plan file, expected mplog.penalty"),
        ({"format": "mplog.penalty", "version": 1, "resolution": 0.1}, "malformed mplog.penalty"),
        (
            {"format": "mplog.penalty", "version": 1, "resolution": 0.1, "origin": [0, 0], "shape": [5, 5],
             "failures": [{"xy": [0, 0], "strength": 1.0, "radius": -1.0}]},
            "failure radius must be positive",
        ),
    ],
)  # fmt: skip
def test_bad_penalty_files_are_one_line_errors(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(content))
    with pytest.raises(InputError, match=message):
        PenaltyGrid.load(path)


def test_a_penalty_on_the_straight_route_makes_the_plan_go_around():
    cm = Costmap.from_grid(empty_grid(size=6.0, resolution=0.05, origin=(-3.0, -3.0)), 0.3)
    planner = MotionPlanner(arc_library(), cm)
    start, goal = (-2.0, 0.0, 0.0), (2.0, 0.0)

    def nearest_to_failure(plan) -> float:
        return float(np.hypot(*densify(plan.poses()).T).min())

    straight = planner.plan(start, goal)
    assert nearest_to_failure(straight) < 0.05
    penalty = PenaltyGrid.covering(cm.grid)
    penalty.add_failure((0.0, 0.0), strength=5.0, radius=1.0)
    around = planner.plan(start, goal, penalty=penalty)
    assert nearest_to_failure(around) > 0.5
    assert around.cost > straight.cost
    assert np.hypot(*(around.end_pose[:2] - goal)) <= 0.25
