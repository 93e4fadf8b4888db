"""Where the robot may stand: an occupancy grid turned into a clearance map for a round footprint.

Collision model: the robot is the disk around base_link that holds its footprint
(``Robot.footprint_radius``), so a pose is free when no obstacle cell lies within that radius, whatever
the heading. A skid steer turns in place, which sweeps exactly that disk, so the model costs nothing in
the motions a planner most needs; it is conservative for the long sides of the body in narrow passages.

The check is a lookup in a Euclidean distance transform (``clearance``, metres from each cell centre to
the nearest obstacle cell centre; off-map counts as obstacle). It is made exact in the one direction
that matters, *never cut a corner*, by a margin: a point anywhere in a cell is at least
``clearance - resolution * sqrt(2)`` from every obstacle square (half a cell diagonal from the point to
its cell centre, half a diagonal from an obstacle centre to its square), and a point between two path
samples ``sample_spacing`` apart is at most ``sample_spacing / 2`` nearer to an obstacle than the nearer
sample. So a path whose samples all lie in cells with ``clearance >= robot_radius + margin`` (margin =
``resolution * sqrt(2) + sample_spacing / 2``) keeps the whole disk off every obstacle square along the
straight segments between its samples, however thin the obstacle.

Starting near an obstacle (``start_clearance``, ``obstacle_distance``): a robot that drifted inside the
margin, or to its very edge, is not in collision and must be able to leave. The escape rule: a pose whose
exact distance to the nearest obstacle square is at least ``start_clearance`` (``robot_radius +
sample_spacing / 2``) may be left by a path each of whose samples lies in a traversable cell or is, exactly,
no nearer to an obstacle than the pose. That keeps the same guarantee: a point between two samples is within
half the spacing of one of them, which is either a traversable sample (the argument above) or one at least
``start_clearance`` from every obstacle square, and so is the pose. So the disk still touches nothing, and
no sample inside the margin is nearer to an obstacle than the pose the path leaves. (The planner applies the
rule at a plan's start and at the states outside traversable space that escaping reaches; see
``mplog.planning.astar``.)
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import distance_transform_edt, label

from mplog.errors import ConfigError, InputError
from mplog.geometry import FloatArray
from mplog.grid import UNKNOWN, OccupancyGrid
from mplog.world import World

UnknownPolicy = Literal["blocked", "free"]

BYTES_PER_CELL = 80
"""What a map costs per grid cell to plan on: the peak resident memory of building the costmap of a generated
100 m x 60 m warehouse at 5 cm (rasterising, the distance transform and its temporaries, the layers) grew by
73 bytes per cell; rounded up."""


def available_memory() -> int:
    """Bytes the system can give without swapping: Linux's MemAvailable (free plus reclaimable cache), else
    all physical memory."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def check_fits(width: float, height: float, resolution: float, available: int | None = None) -> None:
    """Raise ``InputError`` when a ``width`` x ``height`` m map at ``resolution`` would not fit in memory
    (``available`` bytes, by default ``available_memory()``), saying the resolution that would."""
    if available is None:
        available = available_memory()
    cells = math.ceil(width / resolution) * math.ceil(height / resolution)
    need = cells * BYTES_PER_CELL
    if need <= available:
        return
    fits = resolution * math.sqrt(need / available)
    fits = math.ceil(fits * 100.0) / 100.0
    raise InputError(
        f"the map is too large for memory: {width:g} x {height:g} m at {resolution:g} m is {cells:,} cells, "
        f"about {need / 1e9:.1f} GB to plan on, {available / 1e9:.1f} GB available; --resolution {fits:g} would fit"
    )


@dataclass(frozen=True)
class Costmap:
    grid: OccupancyGrid
    """The occupancy grid the costmap was made from."""
    robot_radius: float
    """Radius of the disk that holds the robot's footprint, metres."""
    sample_spacing: float
    """Largest distance between two path samples the collision check relies on, metres."""
    unknown: UnknownPolicy
    """Whether unknown cells are obstacles (``blocked``) or free space (``free``)."""
    obstacle: NDArray[np.bool_]
    """(rows, cols) cells the robot's body must not touch."""
    clearance: FloatArray
    """(rows, cols) metres from each cell centre to the nearest obstacle cell centre (off-map included)."""
    traversable: NDArray[np.bool_]
    """(rows, cols) cells where the robot's centre may be: ``clearance >= required_clearance``."""
    regions: NDArray[np.int32]
    """(rows, cols) label of the 8-connected region of traversable cells each cell is in; 0 where blocked.
    A path can join two poses only if they are in one region (path samples half a cell apart step
    between 8-neighbours)."""

    @classmethod
    def from_grid(
        cls,
        grid: OccupancyGrid,
        robot_radius: float,
        *,
        unknown: UnknownPolicy = "blocked",
        occupied_threshold: int = 50,
        sample_spacing: float | None = None,
    ) -> Costmap:
        """A costmap for a round robot of ``robot_radius`` on ``grid``.

        Cells with a value of ``occupied_threshold`` or more are obstacles; unknown cells follow
        ``unknown``. ``sample_spacing`` defaults to half a cell.
        """
        if not (math.isfinite(robot_radius) and robot_radius > 0):
            raise ConfigError(f"robot radius must be a positive number of metres, got {robot_radius}")
        if unknown not in ("blocked", "free"):
            raise ConfigError(f"unknown cells must be 'blocked' or 'free', got '{unknown}'")
        spacing = 0.5 * grid.resolution if sample_spacing is None else float(sample_spacing)
        if not (math.isfinite(spacing) and spacing > 0):
            raise ConfigError(f"sample spacing must be a positive number of metres, got {sample_spacing}")
        rows, cols = grid.shape
        check_fits(cols * grid.resolution, rows * grid.resolution, grid.resolution)
        obstacle = grid.data >= occupied_threshold
        if unknown == "blocked":
            obstacle |= grid.data == UNKNOWN
        # A border of obstacle cells stands for everything off the map.
        padded = np.pad(obstacle, 1, constant_values=True)
        clearance = distance_transform_edt(~padded)[1:-1, 1:-1] * grid.resolution
        traversable = clearance >= robot_radius + _margin(grid.resolution, spacing)
        regions, _ = label(traversable, structure=np.ones((3, 3), dtype=bool))
        return cls(grid, float(robot_radius), spacing, unknown, obstacle, clearance, traversable, regions)

    @classmethod
    def from_world(cls, world: World, robot_radius: float, resolution: float = 0.05) -> Costmap:
        """The costmap of a world's ground-truth occupancy grid."""
        xmin, xmax, ymin, ymax = world.bounds
        check_fits(xmax - xmin, ymax - ymin, resolution)
        return cls.from_grid(world.occupancy_grid(resolution), robot_radius)

    @property
    def resolution(self) -> float:
        return self.grid.resolution

    @property
    def margin(self) -> float:
        """Clearance beyond the robot radius that makes the sampled check exact (see the module docstring)."""
        return _margin(self.grid.resolution, self.sample_spacing)

    @property
    def required_clearance(self) -> float:
        """Clearance a cell needs for the robot's centre to stand in it, metres."""
        return self.robot_radius + self.margin

    @property
    def start_clearance(self) -> float:
        """Exact metres from every obstacle square a pose in a blocked cell needs to be planned from (see the
        module docstring): the robot radius plus half the sample spacing."""
        return self.robot_radius + 0.5 * self.sample_spacing

    def obstacle_distance(self, xy: ArrayLike) -> FloatArray:
        """Exact metres from map-frame points (..., 2) to the nearest obstacle cell's square, off-map counting as
        obstacle; 0 off the map or in an obstacle cell. Exact up to ``distance_reach``; points farther from every
        obstacle get ``distance_reach``."""
        xy = np.asarray(xy, dtype=float)
        shape = xy.shape[:-1]
        flat = xy.reshape(-1, 2)
        rc, inside = self._cells(flat)
        blocked, dr, dc = self._nearby_obstacles
        k = self._window
        res = self.grid.resolution
        offset = flat - self.grid.center_of(rc)  # the point relative to its cell's centre
        near = blocked[rc[:, :1] + k + dr, rc[:, 1:] + k + dc]  # (N, window) obstacle flags around each point
        gap_x = np.maximum(np.abs(dc * res - offset[:, :1]) - 0.5 * res, 0.0)
        gap_y = np.maximum(np.abs(dr * res - offset[:, 1:]) - 0.5 * res, 0.0)
        d = np.where(near, np.hypot(gap_x, gap_y), self.distance_reach).min(axis=1, initial=self.distance_reach)
        return np.where(inside, d, 0.0).reshape(shape)

    @property
    def distance_reach(self) -> float:
        """Metres up to which ``obstacle_distance`` is exact: the window it searches, at least
        ``required_clearance`` plus a cell (an obstacle square outside it is at least this far in x or y)."""
        return self._window * self.grid.resolution

    @property
    def _window(self) -> int:
        """Half width, in cells, of the window ``obstacle_distance`` searches."""
        return math.ceil(self.required_clearance / self.grid.resolution) + 1

    @cached_property
    def _nearby_obstacles(self) -> tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.int64]]:
        """The obstacle array padded with obstacle (off the map) by the window's half width, and the window's row
        and column offsets (1, W), for ``obstacle_distance``."""
        k = self._window
        blocked = np.pad(self.obstacle, k, constant_values=True)
        dr, dc = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
        return blocked, dr.reshape(1, -1), dc.reshape(1, -1)

    def clearance_at(self, xy: ArrayLike) -> FloatArray:
        """Clearance (metres) of the cells holding map-frame points (..., 2); 0 off the map."""
        rc, inside = self._cells(xy)
        return np.where(inside, self.clearance[rc[..., 0], rc[..., 1]], 0.0)

    def is_traversable(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """Whether the robot's centre may stand at map-frame points (..., 2); False off the map."""
        rc, inside = self._cells(xy)
        return inside & self.traversable[rc[..., 0], rc[..., 1]]

    def region_at(self, xy: ArrayLike) -> NDArray[np.int32]:
        """The traversable region label at map-frame points (..., 2); 0 where blocked or off the map."""
        rc, inside = self._cells(xy)
        return np.where(inside, self.regions[rc[..., 0], rc[..., 1]], 0)

    def regions_near(self, xy: ArrayLike, radius: float) -> set[int]:
        """Labels of the traversable regions with a cell centre within ``radius`` of map-frame point ``xy``."""
        x, y = (float(v) for v in np.asarray(xy, dtype=float).reshape(2))
        res = self.grid.resolution
        lo = self.grid.cell_of([x - radius - res, y - radius - res])
        hi = self.grid.cell_of([x + radius + res, y + radius + res])
        rows, cols = self.grid.shape
        r0, r1 = max(int(lo[0]), 0), min(int(hi[0]) + 1, rows)
        c0, c1 = max(int(lo[1]), 0), min(int(hi[1]) + 1, cols)
        found = {int(self.region_at([x, y]))}
        if r0 < r1 and c0 < c1:
            rr, cc = np.meshgrid(np.arange(r0, r1), np.arange(c0, c1), indexing="ij")
            centers = self.grid.center_of(np.stack([rr, cc], axis=-1))
            near = np.hypot(centers[..., 0] - x, centers[..., 1] - y) <= radius
            found |= {int(v) for v in np.unique(self.regions[r0:r1, c0:c1][near])}
        return found - {0}

    def _cells(self, xy: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        rc = self.grid.cell_of(xy)
        inside = self.grid.contains(xy)
        rows, cols = self.grid.shape
        clipped = np.stack([np.clip(rc[..., 0], 0, rows - 1), np.clip(rc[..., 1], 0, cols - 1)], axis=-1)
        return clipped, inside


def _margin(resolution: float, sample_spacing: float) -> float:
    return resolution * math.sqrt(2.0) + 0.5 * sample_spacing
