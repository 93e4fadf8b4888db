"""The motion-primitive A*: plans in the lab, correctness against exhaustive search, composition, failures."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from planning_helpers import arc, arc_library, densify, distance_to_cells, distance_to_world, empty_grid, with_cells

from mplog.errors import ConfigError, InputError, PlanningError
from mplog.geometry import se2_compose, wrap_angle
from mplog.planning import expansion
from mplog.planning.astar import MotionPlanner, PlannerSettings
from mplog.planning.costmap import Costmap
from mplog.primitives.kinematic import designed_library
from mplog.primitives.primitive import MotionPrimitive
from mplog.robot import Robot
from mplog.world import World

JACKAL = Robot.load("jackal")


@pytest.fixture(scope="module")
def lab() -> tuple[World, Costmap]:
    world = World.load("lab")
    return world, Costmap.from_world(world, JACKAL.footprint_radius)


def _assert_collision_free(world: World, plan, radius: float) -> None:
    assert distance_to_world(world, densify(plan.poses())).min() >= radius


@pytest.mark.parametrize("goal", [(3.0, 2.0), (3.0, -2.0)])
@pytest.mark.parametrize("library", ["arcs", "designed"])
def test_lab_goals_are_reached_collision_free(lab, goal, library):
    world, cm = lab
    pairs = arc_library() if library == "arcs" else designed_library(JACKAL).enabled_exemplars()
    plan = MotionPlanner(pairs, cm).plan((0.0, 0.0, 0.0), goal)
    assert np.hypot(*(plan.end_pose[:2] - goal)) <= 0.25
    _assert_collision_free(world, plan, JACKAL.footprint_radius)
    assert plan.length == pytest.approx(sum(s.length for s in plan.steps))
    assert plan.duration == pytest.approx(len(plan.steps) * 1.0)
    assert plan.expansions > 0 and plan.planning_time > 0


def test_goal_heading_is_met_within_the_yaw_tolerance(lab):
    _, cm = lab
    plan = MotionPlanner(arc_library(), cm).plan((0.0, 0.0, 0.0), (2.0, 1.0, -np.pi / 2))
    assert abs(float(wrap_angle(plan.end_pose[2] + np.pi / 2))) <= 0.35


def test_start_inside_the_goal_region_is_an_empty_plan(lab):
    _, cm = lab
    plan = MotionPlanner(arc_library(), cm).plan((0.0, 0.0, 0.3), (0.1, 0.1))
    assert plan.steps == () and plan.length == 0.0
    np.testing.assert_allclose(plan.end_pose, [0.0, 0.0, 0.3])


# --- A* against exhaustive search --------------------------------------------------------------------------------

LATTICE = [
    (0, arc(0.2, 0.0)),  # 0.2 m straight
    (1, arc(0.2 * np.pi / 2, np.pi / 2)),  # quarter circle of radius 0.2 m, left
    (2, arc(0.2 * np.pi / 2, -np.pi / 2)),  # ... right
    (3, arc(0.0, np.pi / 2)),  # quarter turn in place
    (4, arc(0.4, 0.0)),
]


def _lattice_map(seed: int) -> Costmap:
    """A 4 m map with random blocks; a lattice of 0.2 m and quarter turns keeps every state on cell centres."""
    rng = np.random.default_rng(seed)
    grid = empty_grid(size=4.0, resolution=0.05, origin=(-2.0, -2.0))
    cells = []
    while len(cells) < 6 * 36:
        r, c = rng.integers(10, 70, 2)
        if min(abs(r - 9), abs(r - 61)) < 14 and min(abs(c - 9), abs(c - 69)) < 14:
            continue  # keep the start and goal corners clear
        cells += [(r + i, c + j) for i in range(6) for j in range(6)]
    return Costmap.from_grid(with_cells(grid, cells), 0.15)


def _brute_force(planner: MotionPlanner, start, goal, tol: float) -> float:
    """Dijkstra over exact lattice states (rounded poses), written independently of the planner's loop."""
    costs = planner.costs

    def state(pose):
        return (round(pose[0] / 0.05), round(pose[1] / 0.05), round(float(wrap_angle(pose[2])) / (np.pi / 2)) % 4)

    best = {state(start): 0.0}
    heap = [(0.0, tuple(start))]
    done = set()
    while heap:
        g, pose = heapq.heappop(heap)
        s = state(pose)
        if s in done:
            continue
        done.add(s)
        if math.hypot(pose[0] - goal[0], pose[1] - goal[1]) <= tol:
            return g
        idx, ends = planner.successors(pose)
        for i, end in zip(idx, ends, strict=True):
            t = state(end)
            if g + costs[i] < best.get(t, math.inf) - 1e-12:
                best[t] = g + costs[i]
                heapq.heappush(heap, (g + costs[i], tuple(end)))
    return math.inf


@pytest.mark.parametrize("seed", range(4))
def test_astar_cost_equals_dijkstra_and_brute_force_on_a_lattice(seed):
    cm = _lattice_map(seed)
    start, goal = (-1.55, -1.55, 0.0), (1.45, 1.05)
    kwargs = {"xy_cell": 0.1, "yaw_bins": 4, "xy_tolerance": 0.05, "turn_penalty": 0.1, "escalate_after": 0}
    weighted = MotionPlanner(LATTICE, cm, PlannerSettings(heuristic_weight=1.5, **kwargs))
    if not (cm.is_traversable(start[:2]) and cm.is_traversable(goal)):
        pytest.skip("random blocks covered the start or goal")
    astar = MotionPlanner(LATTICE, cm, PlannerSettings(heuristic="euclidean", heuristic_weight=1.0, **kwargs))
    aware = MotionPlanner(LATTICE, cm, PlannerSettings(heuristic="grid", heuristic_weight=1.0, **kwargs))
    dijkstra = MotionPlanner(LATTICE, cm, PlannerSettings(heuristic="none", **kwargs))
    exhaustive = _brute_force(dijkstra, start, goal, 0.05)
    try:
        a = astar.plan(start, goal)
    except PlanningError:
        assert exhaustive == math.inf
        return
    d = dijkstra.plan(start, goal)
    assert a.cost == pytest.approx(d.cost, abs=1e-9)
    assert aware.plan(start, goal).cost == pytest.approx(d.cost, abs=1e-9)  # the obstacle bound is admissible
    assert a.cost == pytest.approx(exhaustive, abs=1e-9)
    assert a.expansions <= d.expansions
    w = weighted.plan(start, goal)
    assert a.cost - 1e-9 <= w.cost <= 1.5 * a.cost + 1e-9


def test_grid_heuristic_plans_around_obstacles_with_fewer_expansions():
    grid = empty_grid(size=5.0, resolution=0.05, origin=(-2.5, -2.5))
    wall = [(r, 55) for r in range(25, 75)]  # a wall at x = 0.25 m from y = -1.25 to 1.25
    cm = Costmap.from_grid(with_cells(grid, wall), 0.3)
    start, goal = (-1.0, 0.0, 0.0), (1.5, 0.0)
    plain = MotionPlanner(arc_library(), cm, PlannerSettings(heuristic="euclidean")).plan(start, goal)
    aware = MotionPlanner(arc_library(), cm, PlannerSettings(heuristic="grid")).plan(start, goal)
    assert aware.expansions < plain.expansions
    assert aware.cost <= 1.1 * plain.cost


# --- the plan composes ---------------------------------------------------------------------------------------------

primitive_strategy = st.builds(
    lambda v, w, dt: arc(v, w, samples=5, dt=dt),
    st.floats(0.2, 1.0),
    st.floats(-1.5, 1.5),
    st.sampled_from([0.1, 0.2]),
)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    prims=st.lists(primitive_strategy, min_size=3, max_size=8),
    goal=st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)),
    start_yaw=st.floats(-np.pi, np.pi),
)
def test_composing_the_steps_primitives_gives_the_final_pose(prims, goal, start_yaw):
    cm = Costmap.from_grid(empty_grid(size=6.0, resolution=0.1, origin=(-3.0, -3.0)), 0.2)
    prims = [*prims, arc(0.0, 1.0), arc(0.0, -1.0)]
    planner = MotionPlanner(list(enumerate(prims)), cm, PlannerSettings(max_expansions=3000, xy_cell=0.2))
    try:
        plan = planner.plan((0.0, 0.0, start_yaw), goal)
    except PlanningError:
        return
    pose = plan.start
    for step in plan.steps:
        np.testing.assert_allclose(step.start_pose, pose, atol=1e-9)
        pose = se2_compose(pose, prims[step.cluster_id].end_pose)
        np.testing.assert_allclose(step.path[-1], step.end_pose, atol=1e-9)
    np.testing.assert_allclose(pose[:2], plan.end_pose[:2], atol=1e-9)
    assert abs(float(wrap_angle(pose[2] - plan.end_pose[2]))) < 1e-9
    assert math.hypot(pose[0] - goal[0], pose[1] - goal[1]) <= 0.25 + 1e-9


# --- no plan ---------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("start", "goal", "message"),
    [
        ((4.3, 0.0, 0.0), (3.0, 2.0), "start (4.30, 0.00) is inside an obstacle"),
        ((0.0, 0.0, 0.0), (-1.8, 0.8), "goal (-1.80, 0.80) is inside an obstacle"),
        ((0.0, 0.0, 0.0), (-1.8, 1.3), "goal (-1.80, 1.30) is too close to an obstacle"),
        ((0.0, 0.0, 0.0), (9.0, 0.0), "goal (9.00, 0.00) is off the map"),
    ],
)
def test_blocked_or_off_map_endpoints_say_which(lab, start, goal, message):
    _, cm = lab
    with pytest.raises(PlanningError, match=message.replace("(", r"\(").replace(")", r"\)")):
        MotionPlanner(arc_library(), cm).plan(start, goal)


# --- starting near an obstacle ----------------------------------------------------------------------------------------


def _wall_map():
    """A 6 m map with a wall one cell thick along y = 0 .. 0.05, from x = -2 to 2."""
    return with_cells(empty_grid(), [(60, c) for c in range(20, 100)])


@pytest.mark.parametrize("heading", [0.0, np.pi / 2, -np.pi / 2, 3 * np.pi / 4])
def test_a_start_035_m_from_a_wall_plans_away_from_it(heading):
    grid = _wall_map()
    cm = Costmap.from_grid(grid, JACKAL.footprint_radius)
    start = (0.0, -0.35, heading)  # inside the 0.41 m the planner keeps, but the 0.33 m disk touches nothing
    assert not cm.is_traversable(start[:2]) and float(cm.obstacle_distance(start[:2])) == pytest.approx(0.35)
    plan = MotionPlanner(arc_library(), cm).plan(start, (0.0, -2.0))
    assert np.hypot(plan.end_pose[0], plan.end_pose[1] + 2.0) <= 0.25
    # The whole path, densified to the millimetre, never comes nearer to the wall than the start.
    path = densify(np.vstack([np.array(start)[None, :], plan.poses()]), step=0.001)
    assert distance_to_cells(grid, path[:, :2]).min() >= 0.35 - 1e-9


@pytest.mark.parametrize(
    ("y", "message"),
    [
        (-0.2, "is in collision: the disk that holds the footprint overlaps an obstacle 0.200 m away"),
        (-0.335, "is too close to an obstacle: 0.335 m from it; the robot needs 0.345 m"),
        (0.02, "is inside an obstacle"),
    ],
)
def test_a_start_in_real_collision_is_still_an_error(y, message):
    cm = Costmap.from_grid(_wall_map(), JACKAL.footprint_radius)
    with pytest.raises(PlanningError, match=message):
        MotionPlanner(arc_library(), cm).plan((0.0, y, 0.0), (0.0, -2.0))


def test_a_library_without_left_turns_cannot_reach_a_goal_on_the_left():
    grid = empty_grid(size=4.0, resolution=0.05, origin=(-2.0, -2.0))
    cm = Costmap.from_grid(grid, 0.3)
    straight_only = [(0, arc(0.5, 0.0)), (1, arc(0.5, -0.4))]
    with pytest.raises(PlanningError) as err:
        MotionPlanner(straight_only, cm).plan((-1.0, -1.0, 0.0), (-1.0, 1.0))
    text = str(err.value)
    assert "cannot be reached with this library of 2 primitives" in text
    assert "no primitive that turns left" in text
    assert "closest approach" in text


def test_search_limits_say_how_close_the_search_came(lab):
    _, cm = lab
    with pytest.raises(PlanningError, match=r"--max-expansions 5: .*closest approach \d+\.\d\d m"):
        MotionPlanner(arc_library(), cm, PlannerSettings(max_expansions=5)).plan((0, 0, 0), (3.0, 2.0))


def test_a_long_search_raises_its_weight_and_keeps_that_bound():
    grid = empty_grid(size=10.0, resolution=0.05, origin=(-5.0, -5.0))
    cm = Costmap.from_grid(with_cells(grid, [(r, 100) for r in range(20, 200)]), JACKAL.footprint_radius)  # x = 0
    pairs = designed_library(JACKAL).enabled_exemplars()

    def plan(**kwargs):
        return MotionPlanner(pairs, cm, PlannerSettings(**kwargs)).plan((-2.0, 0.0, 3.1), (2.0, 0.0))

    optimum = plan(heuristic_weight=1.0, escalate_after=0)
    steady = plan(escalate_after=0)
    assert steady.expansions > 1000
    raised = plan(escalate_after=64, escalated_weight=3.0)
    assert raised.expansions < steady.expansions / 10
    assert optimum.cost - 1e-9 <= raised.cost <= 3.0 * optimum.cost
    assert plan(escalate_after=64, escalated_weight=1.05).expansions == steady.expansions  # never lower, no change


def test_reweighing_the_open_list_gives_every_entry_its_new_f_and_keeps_heap_order():
    rng = np.random.default_rng(0)
    n = 50
    nodes = np.column_stack([rng.uniform(-5, 5, (n, 2)), np.zeros(n), rng.uniform(0, 10, n)])
    tree = expansion.Tree(
        nodes, np.zeros((n, 3), dtype=np.int64), rng.uniform(0, 20, n), -nodes[:, 3], np.arange(n), np.array([n, n, 0])
    )
    goal = np.array([1.0, 2.0, 0.0, 2.0, 1.0])  # straight line to (1, 2) times 2
    expansion.reweigh(expansion.Heuristic(goal, np.zeros(0), np.zeros(4), np.zeros(0), np.zeros(6)), tree)
    f = nodes[tree.heap_id, 3] + 2.0 * np.hypot(nodes[tree.heap_id, 0] - 1.0, nodes[tree.heap_id, 1] - 2.0)
    np.testing.assert_array_equal(tree.heap_f, f)
    popped = [expansion._heap_pop(tree.heap_f, tree.heap_g, tree.heap_id, size) for size in range(n, 0, -1)]
    order = nodes[popped, 3] + 2.0 * np.hypot(nodes[popped, 0] - 1.0, nodes[popped, 1] - 2.0)
    assert np.all(np.diff(order) >= 0.0)


def test_bad_settings_are_config_errors():
    with pytest.raises(ConfigError, match="escalate after"):
        PlannerSettings(escalate_after=-1)
    with pytest.raises(ConfigError, match="escalated weight"):
        PlannerSettings(escalated_weight=0.5)
    with pytest.raises(ConfigError):
        PlannerSettings(yaw_bins=0)
    with pytest.raises(ConfigError):
        PlannerSettings(heuristic="magic")  # type: ignore[arg-type]


def test_no_moving_primitive_means_no_plan():
    cm = Costmap.from_grid(empty_grid(size=4.0, origin=(-2.0, -2.0)), 0.3)
    spin = [(0, MotionPrimitive(commands=[[0.0, 1.0]] * 5, dt=[0.2] * 5, path=arc(0.0, 1.0).path))]
    with pytest.raises(InputError, match="the library has no primitive that moves: its 1 primitives"):
        MotionPlanner(spin, cm)


def test_a_goal_behind_a_closed_wall_fails_at_once():
    grid = empty_grid(size=4.0, resolution=0.05, origin=(-2.0, -2.0))
    cm = Costmap.from_grid(with_cells(grid, [(r, 40) for r in range(80)]), 0.3)
    with pytest.raises(PlanningError, match="no collision-free corridor joins them") as err:
        MotionPlanner(arc_library(), cm).plan((-1.0, 0.0, 0.0), (1.0, 0.0))
    assert "expansions" not in str(err.value)


@pytest.mark.parametrize("kept", [True, False])
def test_a_planner_plans_alike_after_other_searches_and_failed_ones(lab, kept, monkeypatch):
    """The closed set a planner keeps between searches (or a fresh one, above the size it keeps) starts every
    search empty: a plan after others, and after one stopped at a limit, is the fresh planner's plan."""
    if not kept:
        monkeypatch.setattr("mplog.planning.astar.KEPT_CLOSED_SET_BYTES", 0)
    _, cm = lab
    pairs = designed_library(JACKAL).enabled_exemplars()
    used = MotionPlanner(pairs, cm)
    used.plan((0.0, 0.0, 0.0), (3.0, -2.0))
    limited = MotionPlanner(pairs, cm, PlannerSettings(max_expansions=20))
    limited._kept_closed_set = used._closed_set()  # the failed search runs on the used planner's array
    with pytest.raises(PlanningError, match="max-expansions"):
        limited.plan((0.0, 0.0, 0.0), (3.0, 2.0))
    if kept:
        assert not used._closed_set().any()
    again, fresh = used.plan((-1.0, 1.0, 1.0), (3.0, 2.0)), MotionPlanner(pairs, cm).plan((-1.0, 1.0, 1.0), (3.0, 2.0))
    assert (again.cost, again.expansions, len(again.steps)) == (fresh.cost, fresh.expansions, len(fresh.steps))
    assert [s.cluster_id for s in again.steps] == [s.cluster_id for s in fresh.steps]
