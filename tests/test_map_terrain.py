"""The extracted map off a level floor: a ramp the robot can drive is free, obstacles stay occupied."""

from __future__ import annotations

import numpy as np

from mplog.grid import FREE, OCCUPIED, UNKNOWN
from mplog.io.map_files import load_map
from mplog.odometry.ground import DrivableGround


def _values(grid, x: tuple[float, float], y: tuple[float, float]) -> np.ndarray:
    xs, ys = np.meshgrid(np.arange(*x, 0.05), np.arange(*y, 0.05))
    return grid.value_at(np.stack([xs, ys], axis=-1).reshape(-1, 2))


def test_the_ramp_in_a_short_yard_log_is_free_in_the_map_and_a_box_and_the_fence_stay_occupied(mplog, tmp_path):
    bag, out = tmp_path / "yard.mcap", tmp_path / "out"
    assert mplog("synth", "--world", "yard", "--duration", "3", "--azimuth-step", "2", "-o", bag)[0] == 0
    assert mplog("extract", bag, "-o", out, "--no-library")[0] == 0
    grid = load_map(out / "map.yaml")
    # The 10-degree incline in front of the start (x 0.75 to 2.75 m, up to 0.35 m high): with heights taken
    # from the floor under the robot, 88% of its seen cells were obstacles.
    incline = _values(grid, (1.0, 2.7), (-1.0, 1.0))
    seen = incline != UNKNOWN
    assert seen.mean() > 0.5
    assert np.mean(incline[seen] == FREE) > 0.9
    box = _values(grid, (7.0, 8.0), (3.0, 4.0))  # a 0.9 m box beyond the ramp
    fence = _values(grid, (8.85, 9.15), (-3.0, 3.0))  # the yard's far fence
    assert np.count_nonzero(box == OCCUPIED) >= 10
    assert np.count_nonzero(fence == OCCUPIED) >= 100


def _surface(x: tuple[float, float], y: tuple[float, float], height) -> np.ndarray:
    """Points (N, 3) every 5 cm over a rectangle, at ``height(x)``."""
    xs, ys = (g.ravel() for g in np.meshgrid(np.arange(*x, 0.05), np.arange(*y, 0.05)))
    return np.stack([xs, ys, height(xs)], axis=-1)


def test_drivable_ground_climbs_a_gentle_ramp_but_not_onto_a_box_top():
    # Seen from a base 0.3 m above the floor: floor ahead, a 10-degree incline beyond it, and beside the
    # floor a box whose flat top stands 0.3 m higher.
    slope = np.tan(np.radians(10.0))
    floor = _surface((1.0, 3.0), (-1.0, 1.0), lambda x: np.full_like(x, -0.3))
    ramp = _surface((3.0, 5.0), (-1.0, 1.0), lambda x: -0.3 + (x - 3.0) * slope)
    box = _surface((1.0, 3.0), (1.0, 2.0), lambda x: np.zeros_like(x))
    drivable = DrivableGround(top=0.2, max_slope_deg=20.0, max_step=0.03)
    drivable.add(np.eye(4), np.concatenate([floor, ramp, box]), floor_z=-0.3)
    floor_h, ramp_h, box_h = drivable.heights_at(np.array([[2.0, 0.0], [4.6, 0.0], [2.0, 1.5]]))
    assert abs(floor_h + 0.3) < 1e-9
    assert abs(ramp_h - (-0.3 + 1.6 * slope)) < 0.03  # up the ramp, its cell's mean height
    assert np.isnan(box_h)  # flat, and mapped, but a 0.3 m step up from the floor beside it
    assert np.isfinite(drivable.map.heights_at(drivable.map._key(np.array([[2.0, 1.5]]))))[0]
