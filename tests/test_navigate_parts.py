"""The navigator's parts on their own: failures for the penalty grid, the greedy step and its clearing recovery,
and the paper's execution (drive the plan on, replan only after an inconsistent primitive)."""

from __future__ import annotations

import itertools
from types import SimpleNamespace

import numpy as np
import pytest
from adapt_helpers import observed_library
from planning_helpers import arc_library, empty_grid, with_cells

from mplog.adapt.navigate import (
    QUICK_WEIGHT,
    NavigatorSettings,
    _ahead,
    _greedy_plan,
    _plan,
    _record_failure,
    _Run,
    run_adaptive,
)
from mplog.errors import ConfigError
from mplog.planning.astar import MotionPlanner, PlannerSettings
from mplog.planning.costmap import Costmap
from mplog.planning.penalty import PenaltyGrid
from mplog.planning.primitive_set import PrimitiveSet
from mplog.sim.faults import Faults
from mplog.sim.record import SimRecord
from mplog.sim.run_result import NavigationTask
from mplog.world import World

RADIUS = 0.3


def _planner(grid=None, settings: PlannerSettings | None = None) -> MotionPlanner:
    grid = empty_grid() if grid is None else grid
    costmap = Costmap.from_grid(grid, RADIUS)
    primitives = PrimitiveSet.from_pairs(arc_library(), costmap.sample_spacing)
    return MotionPlanner(primitives, costmap, settings or PlannerSettings())


def _sim_record(xs: np.ndarray, collision: np.ndarray) -> SimRecord:
    """A record driving along x at the given positions, touching where ``collision`` says."""
    n = len(xs)
    se3 = np.tile(np.eye(4), (n, 1, 1))
    se3[:, 0, 3] = xs
    return SimRecord(np.arange(n) * 0.1, se3, np.zeros((n, 4)), np.zeros((n, 4)), collision)


def _step(collided: bool, start=(0.0, 0.0, 0.0)) -> dict:
    return {"collided": collided, "start": np.array(start), "cluster_id": 4}


def test_a_collision_is_laid_where_the_chassis_first_touched() -> None:
    record = _sim_record(np.linspace(0.0, 0.9, 10), np.arange(10) >= 6)
    sim = SimpleNamespace(record=record, time=0.9)
    state, penalty = _Run(), PenaltyGrid.covering(empty_grid())
    _record_failure(state, penalty, NavigatorSettings(), sim, 0.0, _step(True), 0.0)
    (failure,) = state.failures
    assert failure["reason"] == "collision" and failure["cluster_id"] == 4
    np.testing.assert_allclose(failure["xy"], [0.6, 0.0])
    assert penalty.value_at([0.6, 0.0]) == pytest.approx(NavigatorSettings().penalty_strength, rel=0.1)


def test_a_deviation_beyond_failure_xy_is_laid_where_the_step_started_and_a_smaller_one_is_not() -> None:
    sim = SimpleNamespace(record=_sim_record(np.zeros(3), np.zeros(3, bool)), time=0.3)
    settings = NavigatorSettings(failure_xy=0.5)
    state, penalty = _Run(), PenaltyGrid.covering(empty_grid())
    _record_failure(state, penalty, settings, sim, 0.0, _step(False, (1.0, -0.5, 0.3)), 0.49)
    assert not state.failures and not penalty.failures
    _record_failure(state, penalty, settings, sim, 0.0, _step(False, (1.0, -0.5, 0.3)), 0.51)
    assert [f["reason"] for f in state.failures] == ["deviation"]
    np.testing.assert_allclose(state.failures[0]["xy"], [1.0, -0.5])


def test_the_greedy_step_is_the_free_primitive_ending_nearest_the_goal_and_minds_the_penalty() -> None:
    planner = _planner()
    penalty = PenaltyGrid.covering(planner.costmap.grid)
    pose, goal = np.array([0.0, 0.0, 0.0]), np.array([2.0, 1.0])
    plan = _greedy_plan(planner, pose, goal, penalty)
    assert plan is not None and len(plan.steps) == 1 and plan.settings["greedy"] and not plan.settings["clearing"]
    _, ends = planner.successors(pose)
    distances = np.hypot(*(ends[:, :2] - goal).T)
    np.testing.assert_allclose(plan.steps[0].end_pose, ends[np.argmin(distances)])
    penalty.add_failure(plan.steps[0].end_pose[:2], strength=5.0, radius=0.3)
    other = _greedy_plan(planner, pose, goal, penalty)
    assert other is not None and other.steps[0].cluster_id != plan.steps[0].cluster_id


def test_the_greedy_step_never_drives_into_an_obstacle() -> None:
    """A wall right ahead: the nearest-to-goal primitives would cross it, so a free one is chosen instead."""
    grid = with_cells(empty_grid(), [(r, c) for r in range(0, 120) for c in (72, 73)])  # a wall at x = 0.6 m
    planner = _planner(grid)
    plan = _greedy_plan(planner, np.array([0.0, 0.0, 0.0]), np.array([2.0, 0.0]), PenaltyGrid.covering(grid))
    assert plan is not None
    end = plan.steps[0].end_pose
    assert end[0] < 0.6 - RADIUS and bool(planner.costmap.is_traversable(end[:2]))


def test_too_close_to_plan_from_the_greedy_step_clears_away_or_gives_up() -> None:
    """Nearer to a wall than the planner starts from: the recovery drives along or away, never nearer; with the
    footprint's disk over the wall it backs off first; from inside the wall, nothing."""
    grid = with_cells(empty_grid(), [(r, c) for r in range(0, 120) for c in (72, 73)])  # wall face at x = 0.6 m
    planner = _planner(grid)
    pose = np.array([0.6 - RADIUS - 0.005, 0.0, np.pi / 2])  # 5 mm of clearance, facing along the wall
    distance = float(planner.costmap.obstacle_distance(pose[:2]))
    assert RADIUS < distance < planner.costmap.start_clearance
    assert planner.successors(pose)[0].size == 0  # the planner's own rule: nothing from here
    plan = _greedy_plan(planner, pose, np.array([-2.0, 1.0]), PenaltyGrid.covering(grid))
    assert plan is not None and plan.settings["clearing"]
    samples = plan.steps[0].path[:, :2]
    assert planner.costmap.obstacle_distance(samples).min() >= distance
    overlapping = np.array([0.6 - RADIUS + 0.01, 0.0, np.pi / 2])
    plan = _greedy_plan(planner, overlapping, np.array([3.0, 0.0]), PenaltyGrid.covering(grid))  # goal beyond it
    assert plan is not None and plan.settings["clearing"]
    clear = planner.costmap.obstacle_distance(np.vstack([overlapping[:2], plan.steps[0].path[:, :2]]))
    assert clear[-1] == clear.max() > clear[0] and clear.min() >= clear[0]  # away from the wall, whatever the goal
    inside = np.array([0.61, 0.0, 0.0])
    assert _greedy_plan(planner, inside, np.array([-2.0, 1.0]), PenaltyGrid.covering(grid)) is None


def _starved(weight: float = 1.05) -> MotionPlanner:
    """A planner whose budget (one expansion) fails every search that does not start in the goal region."""
    return _planner(settings=PlannerSettings(max_expansions=1, heuristic_weight=weight))


def test_a_failed_replan_keeps_to_the_last_searched_plan_from_where_the_robot_is() -> None:
    pose, goal = np.array([0.0, 0.0, 0.0]), np.array([2.0, 1.0])
    penalty = PenaltyGrid.covering(empty_grid())
    searched = _planner().plan(pose, goal)
    assert len(searched.steps) >= 3
    ahead = _ahead(searched, 0, ())
    assert ahead == searched.steps[1:]
    here = searched.steps[0].end_pose + np.array([0.05, -0.03, 0.04])  # where the robot really ended
    kept = _plan([_starved(), _starved(QUICK_WEIGHT)], here, goal, penalty, first=False, ahead=ahead)
    assert kept.settings["kept"] and not kept.settings.get("greedy") and "fallback" in kept.settings
    (step,) = kept.steps
    assert step.cluster_id == ahead[0].cluster_id
    np.testing.assert_allclose(step.start_pose, here)  # driven from the observed pose, not the planned one
    assert _ahead(kept, 0, ahead) == ahead[1:]
    greedy = _plan([_starved(), _starved(QUICK_WEIGHT)], here, goal, penalty, first=False, ahead=())
    assert greedy.settings["greedy"] and _ahead(greedy, 0, ahead) == ()


def test_a_kept_step_that_would_collide_from_where_the_robot_is_gives_way_to_the_greedy_step() -> None:
    """The last plan's next primitive crosses a wall once the robot has drifted towards it: not kept."""
    pose, goal = np.array([0.0, 0.0, 0.0]), np.array([2.0, 0.0])
    searched = _planner().plan(pose, goal)
    ahead = _ahead(searched, 0, ())
    wall = with_cells(empty_grid(), [(r, c) for r in range(0, 120) for c in (72, 73)])  # a wall at x = 0.6 m
    penalty = PenaltyGrid.covering(wall)
    starved = [_planner(wall, PlannerSettings(max_expansions=1, heuristic_weight=w)) for w in (1.05, QUICK_WEIGHT)]
    plan = _plan(starved, np.array([0.0, 0.0, 0.0]), goal, penalty, first=False, ahead=ahead)
    assert plan.settings["greedy"]
    assert bool(starved[0].costmap.is_traversable(plan.steps[0].end_pose[:2]))


def test_the_quick_search_follows_a_failed_tight_one() -> None:
    """Tight search out of budget, the weighted one within it: its plan, to the task's tolerance."""
    pose, goal = np.array([0.0, 0.0, 0.0]), np.array([2.0, 1.0])
    quick = _planner(settings=PlannerSettings(xy_tolerance=0.25, heuristic_weight=QUICK_WEIGHT))
    plan = _plan([_starved(), quick], pose, goal, PenaltyGrid.covering(empty_grid()), first=False)
    assert plan.steps and plan.settings["heuristic_weight"] == QUICK_WEIGHT
    assert np.hypot(*(plan.steps[-1].end_pose[:2] - goal)) <= 0.25


def _replans_only_after_inconsistent_primitives(run) -> None:
    """Each plan after the first starts where a primitive failed its check (or touched something), or where the
    plan before it ran out of primitives; every primitive before that was consistent."""
    steps, plans = run.details["steps"], run.details["plans"]
    assert run.success and len(plans) < len(steps)
    failed = [s.get("case", "consistent") != "consistent" or s["collided"] for s in steps]
    first = 0
    for before, plan in itertools.pairwise(plans):
        last = next(i for i, s in enumerate(steps) if s["t_end"] == plan["t"])
        assert failed[last] or last == first + len(before["steps"]) - 1
        assert not any(failed[first:last])
        first = last + 1


def test_paper_execution_drives_the_plan_on_and_replans_only_after_an_inconsistent_primitive() -> None:
    library = observed_library()
    task = NavigationTask(World.load("open"), library.robot, goal=(2.5, 1.0), time_limit=15.0)
    healthy = run_adaptive(task, library, NavigatorSettings(execution="paper"))
    _replans_only_after_inconsistent_primitives(healthy)
    assert healthy.details["adaptation"]["plans"] <= 2, "healthy, at most the start from rest surprises it"
    capped = observed_library()
    faulty = NavigationTask(World.load("open"), capped.robot, goal=(2.5, 1.0), faults=Faults(right_speed_cap=4.0))
    run = run_adaptive(faulty, capped, NavigatorSettings(execution="paper"))
    _replans_only_after_inconsistent_primitives(run)
    assert len(run.details["plans"]) > 1


def test_unknown_execution_is_refused() -> None:
    with pytest.raises(ConfigError, match="execution"):
        NavigatorSettings(execution="open-loop")


def corridor_world(width: float) -> World:
    """An 8 m x 4 m room with a 3 m corridor of ``width`` in its middle, along x."""
    h = width / 2 + 0.5
    boxes = [{"center": [0.5, sy * h], "size": [3.0, 1.0, 1.0]} for sy in (1, -1)]
    room = {"center": [0, 0], "size": [8.0, 4.0], "wall_height": 1.0, "wall_thickness": 0.15}
    return World.from_dict({"name": "corridor", "room": room, "box": boxes})


def test_a_degraded_robot_in_a_narrow_corridor_records_where_it_got_stuck() -> None:
    """Left wheels capped at 2 rad/s, every primitive veers left: in a corridor with 0.14 m to spare it ends up
    too close to the wall to plan from, clears away, and the penalty grid holds those places (and those where no
    plan was found within the budget), in the corridor."""
    library = observed_library()
    task = NavigationTask(corridor_world(0.95), library.robot, (3.0, 0.0), (-2.5, 0.0, 0.0), Faults(left_speed_cap=2.0))
    run = run_adaptive(task, library, NavigatorSettings(adapt=False))
    failures, plans = run.details["failures"], run.details["plans"]
    assert failures and any(p["clearing"] for p in plans)
    assert len(failures) == sum(p["greedy"] for p in plans) + sum(s["collided"] for s in run.details["steps"])
    for f in failures:
        assert -1.2 < f["xy"][0] < 2.2 and abs(f["xy"][1]) < 0.48, f  # along the corridor


def test_predicted_clusters_stand_in_for_commands_never_driven() -> None:
    """Right wheels capped at 4 rad/s: after a few inconsistent primitives the drive model predicts the undriven
    ones; each prediction carries its root's commands, and the root had not been driven when it was predicted.
    (How good the predictions are is ``test_drive_model``'s.)"""
    library = observed_library()
    task = NavigationTask(World.load("open"), library.robot, (2.5, 1.0), faults=Faults(right_speed_cap=4.0))
    run = run_adaptive(task, library, NavigatorSettings(predict=True))
    predicted = run.details["adaptation"]["predicted"]
    assert run.success and predicted
    steps = run.details["steps"]
    first = next(i for i, s in enumerate(steps) if s.get("predicted"))
    driven_before = {s["cluster_id"] for s in steps[: first + 1]}
    for cid in predicted:
        c = library.cluster(cid) if any(x.id == cid for x in library) else None
        if c is None:  # forgotten again within its family's cap
            continue
        root = library.cluster(c.parent)
        assert c.exemplar.source == "predicted" and c.parent not in driven_before
        np.testing.assert_array_equal(c.exemplar.commands, root.exemplar.commands)
        assert not np.allclose(c.exemplar.path, root.exemplar.path)
