"""The costmap's collision check: conservative where it must be, and never cutting a corner."""

from __future__ import annotations

import numpy as np
import pytest
from planning_helpers import arc, arc_library, densify, distance_to_cells, empty_grid, with_cells

from mplog.errors import ConfigError, InputError
from mplog.grid import UNKNOWN
from mplog.planning.astar import MotionPlanner
from mplog.planning.costmap import Costmap, check_fits

RADIUS = 0.3


def test_clearance_counts_off_map_as_obstacle():
    cm = Costmap.from_grid(empty_grid(size=4.0, origin=(-2.0, -2.0)), RADIUS)
    assert cm.is_traversable([0.0, 0.0])
    assert not cm.is_traversable([-1.9, 0.0])  # 0.1 m from the map's edge
    assert not cm.is_traversable([5.0, 0.0])  # off the map
    assert cm.clearance_at([0.0, 0.0]) == pytest.approx(2.0, abs=0.06)
    assert cm.required_clearance == pytest.approx(RADIUS + 0.05 * np.sqrt(2) + 0.0125)


def test_unknown_cells_are_blocked_unless_told_otherwise():
    grid = empty_grid(size=4.0, origin=(-2.0, -2.0))
    grid = with_cells(grid, [(r, c) for r in range(38, 42) for c in range(38, 42)], value=UNKNOWN)
    assert not Costmap.from_grid(grid, RADIUS).is_traversable([0.0, 0.0])
    assert Costmap.from_grid(grid, RADIUS, unknown="free").is_traversable([0.0, 0.0])
    with pytest.raises(ConfigError):
        Costmap.from_grid(grid, RADIUS, unknown="maybe")  # type: ignore[arg-type]
    with pytest.raises(ConfigError):
        Costmap.from_grid(grid, -1.0)


def _diagonal_wall_map() -> tuple:
    """A 4 m map split by a wall one cell thick running diagonally: its cells touch only at corners."""
    grid = empty_grid(size=4.0, origin=(-2.0, -2.0))
    n = grid.shape[0]
    return with_cells(grid, [(i, i) for i in range(n)])


def test_a_thin_diagonal_wall_is_never_crossed():
    grid = _diagonal_wall_map()
    cm = Costmap.from_grid(grid, RADIUS)
    planner = MotionPlanner([(0, arc(1.0, 0.0))], cm)  # a straight 1 m primitive
    rng = np.random.default_rng(0)
    crossing = 0
    for _ in range(400):
        x, y = rng.uniform(-1.5, 1.5, 2)
        heading = np.arctan2(1.0, -1.0) if y < x else np.arctan2(-1.0, 1.0)  # towards and across the wall
        pose = np.array([x, y, heading + rng.uniform(-0.6, 0.6)])
        if not cm.is_traversable(pose[:2]):
            continue
        idx, _ = planner.successors(pose)
        end = pose[:2] + np.array([np.cos(pose[2]), np.sin(pose[2])])
        if np.sign(end[1] - end[0]) != np.sign(y - x):
            crossing += 1
            assert idx.size == 0, f"a primitive from {pose} crosses the wall"
    assert crossing > 20


def test_accepted_paths_keep_the_whole_disk_off_every_obstacle_square():
    """Property: whatever the check accepts keeps clearance >= radius all along, to the millimetre."""
    grid = _diagonal_wall_map()
    grid = with_cells(grid, [(10, c) for c in range(50, 70)] + [(r, 20) for r in range(50, 60)])
    cm = Costmap.from_grid(grid, RADIUS)
    planner = MotionPlanner([(0, arc(1.0, 0.0)), (1, arc(0.8, 1.2))], cm)
    rng = np.random.default_rng(1)
    accepted = 0
    for _ in range(300):
        pose = np.array([*rng.uniform(-1.7, 1.7, 2), rng.uniform(-np.pi, np.pi)])
        if not cm.is_traversable(pose[:2]):
            continue
        for i in planner.successors(pose)[0]:
            c, s = np.cos(pose[2]), np.sin(pose[2])
            samples = np.vstack([[0.0, 0.0], planner.primitives.points[i]])
            world = densify(pose[:2] + samples @ np.array([[c, s], [-s, c]]), step=0.001)
            assert distance_to_cells(grid, world).min() >= RADIUS - 1e-9
            accepted += 1
    assert accepted > 50


def test_without_the_margin_a_centre_lookup_would_cut_the_corner():
    """The margin is needed: a plain 'clearance >= radius' at the samples accepts a path that touches the wall."""
    grid = _diagonal_wall_map()
    cm = Costmap.from_grid(grid, RADIUS)
    rng = np.random.default_rng(2)
    touched = 0
    for _ in range(2000):
        xy = rng.uniform(-1.5, 1.5, 2)
        if cm.clearance_at(xy) >= RADIUS and distance_to_cells(grid, xy[None, :])[0] < RADIUS:
            touched += 1
            assert not cm.is_traversable(xy)
    assert touched > 0


# --- starting near an obstacle ---------------------------------------------------------------------------------------


def _boxes_map() -> tuple:
    """A 4 m map with a thin diagonal wall and two blocks, all well inside the map's edges."""
    grid = empty_grid(size=4.0, origin=(-2.0, -2.0))
    cells = [(20 + i, 20 + i) for i in range(25)] + [(r, c) for r in range(50, 58) for c in range(50, 62)]
    return with_cells(grid, cells + [(r, 25) for r in range(55, 70)])


def test_obstacle_distance_is_the_exact_distance_to_the_nearest_obstacle_square():
    grid = _boxes_map()
    cm = Costmap.from_grid(grid, RADIUS)
    xy = np.random.default_rng(3).uniform(-1.2, 1.2, (3000, 2))
    exact = distance_to_cells(grid, xy)
    reach = cm.distance_reach
    assert reach >= cm.required_clearance + cm.resolution
    near = exact <= reach
    assert near.sum() > 500 and (~near).sum() > 100
    np.testing.assert_allclose(cm.obstacle_distance(xy)[near], exact[near], atol=1e-12)
    assert (cm.obstacle_distance(xy)[~near] == reach).all()  # farther points: the reach
    assert cm.obstacle_distance([-1.98, 0.0]) == pytest.approx(0.02)  # off the map counts as obstacle
    assert cm.obstacle_distance([5.0, 0.0]) == 0.0
    assert cm.start_clearance == pytest.approx(RADIUS + 0.0125)


def test_escaping_paths_keep_the_disk_off_every_square_and_never_get_closer():
    """Property: from plan starts near obstacles (inside the margin or at its edge), whatever the check accepts
    keeps the whole disk off every obstacle square, and no sample inside the margin is nearer to one than the start."""
    grid = _boxes_map()
    cm = Costmap.from_grid(grid, RADIUS)
    planner = MotionPlanner(arc_library(), cm)
    rng = np.random.default_rng(4)
    inside = edge = refused = 0
    for _ in range(4000):
        pose = np.array([*rng.uniform(-1.2, 1.2, 2), rng.uniform(-np.pi, np.pi)])
        floor = float(cm.obstacle_distance(pose[:2]))
        if not cm.start_clearance <= floor <= cm.required_clearance + 0.05:
            continue
        idx, _ = planner.successors(pose)
        refused += len(planner.primitives) - idx.size
        c, s = np.cos(pose[2]), np.sin(pose[2])
        for i in idx:
            samples = pose[:2] + planner.primitives.points[i] @ np.array([[c, s], [-s, c]])
            world = densify(np.vstack([pose[:2], samples]), step=0.001)
            assert distance_to_cells(grid, world).min() >= RADIUS - 1e-9
            margin = ~cm.is_traversable(samples)
            assert (distance_to_cells(grid, samples[margin]) >= floor - 1e-9).all()
            if not cm.is_traversable(pose[:2]):
                inside += 1
            elif margin.any():
                edge += 1  # a traversable start whose primitive grazes the margin, accepted by the escape rule
    assert inside > 100 and edge > 20 and refused > 100


def test_a_map_too_large_for_memory_says_what_resolution_would_fit():
    check_fits(100.0, 60.0, 0.05, available=10**9)  # 2.4 million cells, 192 MB
    with pytest.raises(InputError) as err:
        check_fits(100.0, 60.0, 0.05, available=10**8)
    message = str(err.value)
    assert message.startswith("the map is too large for memory: 100 x 60 m at 0.05 m is 2,400,000 cells")
    fits = float(message.rsplit("--resolution ", 1)[1].split()[0])
    check_fits(100.0, 60.0, fits, available=10**8)
    assert fits < 0.08
