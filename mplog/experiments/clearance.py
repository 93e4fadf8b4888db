"""How close a run's chassis came to an obstacle: the closest approach reported beside success and collisions.

The footprint's outline (its polygon's edges, sampled every ``OUTLINE_STEP``) is placed at the true poses of
the run, every ``TIME_STEP`` seconds, and each point's exact distance to the nearest obstacle cell of the
world's 5 cm ground-truth grid is taken (``Costmap.obstacle_distance``; obstacle cells cover every cell an
obstacle overlaps, so this errs by at most a cell towards the obstacle). Distances beyond the costmap's exact
reach (about 0.5 m) are reported as that reach.
"""

from __future__ import annotations

import numpy as np

from mplog.geometry import FloatArray
from mplog.planning.costmap import Costmap
from mplog.robot import Robot
from mplog.sim.run_result import RunResult

OUTLINE_STEP = 0.05
"""Metres between sampled points of the footprint's outline."""
TIME_STEP = 0.05
"""Simulated seconds between the poses checked."""


def outline(robot: Robot) -> FloatArray:
    """(N, 2) points along the footprint polygon's edges in base_link."""
    corners = robot.footprint
    points = []
    for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / OUTLINE_STEP)))
        points.append(a + np.linspace(0.0, 1.0, n, endpoint=False)[:, None] * (b - a))
    return np.concatenate(points)


def closest_approach(run: RunResult, costmap: Costmap, robot: Robot) -> float:
    """Metres between the chassis and the nearest obstacle cell over the whole run (0: touching)."""
    traj = run.trajectory
    times = np.arange(traj.t[0], traj.t[-1], TIME_STEP)
    poses = traj.interpolate(np.append(times, traj.t[-1]))
    local = outline(robot)
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    x = poses[:, :1] + c * local[:, 0] - s * local[:, 1]
    y = poses[:, 1:2] + s * local[:, 0] + c * local[:, 1]
    return float(costmap.obstacle_distance(np.stack([x, y], axis=-1)).min())
