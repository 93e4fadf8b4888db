"""The paper's beta penalty grid: places where executions failed make the search look elsewhere first.

A failure at a point raises the heuristic of the cells around it, most at the failure and less with
distance: a cone of height ``strength`` (metres of path, the heuristic's unit) that falls to nothing at
``radius``. Failures add up, so a place that failed twice weighs twice. The grid is a list of failures
laid over cells, and the file (``mplog.penalty``) stores the list, so a saved grid reloads exactly.

How it meets A*: the planner adds ``beta`` (times the heuristic's scale and weight) to its consistent
straight-line heuristic, as the paper does, to steer the search. The sum is neither admissible nor
consistent, so with a penalty the plan's cost carries no bound: it may take a longer way round a place
that failed, which is the point. What remains: every plan is still a collision-free sequence of library
primitives ending in the goal region (the penalty changes only the order of expansion, never the
collision check or the goal test), and nothing is pruned for its penalty, so on a lattice (states on cell
representatives) every goal reachable without the penalty is reached with it. With continuous states the
first state expanded in a cell stands for the cell, and a penalty can change which state that is. Without
failures beta is zero everywhere and the search is exactly the one without a penalty.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from mplog.errors import InputError
from mplog.geometry import FloatArray
from mplog.grid import OccupancyGrid
from mplog.io.jsonfile import read_document, write_document

PENALTY_FORMAT_VERSION = 1
DEFAULT_STRENGTH = 2.0
DEFAULT_RADIUS = 1.0


@dataclass(frozen=True)
class Failure:
    """Where an execution failed, and how much and how far that raises the heuristic."""

    xy: tuple[float, float]
    strength: float = DEFAULT_STRENGTH
    """Heuristic increase at the failure, metres of path."""
    radius: float = DEFAULT_RADIUS
    """Distance at which the increase has fallen to zero, metres."""


class PenaltyGrid:
    """beta over a grid of cells; ``value_at`` is zero off the grid."""

    def __init__(self, resolution: float, origin: tuple[float, float], shape: tuple[int, int]) -> None:
        if not (np.isfinite(resolution) and resolution > 0):
            raise InputError(f"penalty grid resolution must be positive, got {resolution}")
        rows, cols = (int(s) for s in shape)
        if rows < 1 or cols < 1:
            raise InputError(f"penalty grid needs at least one cell, got shape {shape}")
        self.resolution = float(resolution)
        self.origin = (float(origin[0]), float(origin[1]))
        self.values: FloatArray = np.zeros((rows, cols))
        self.failures: list[Failure] = []
        self._frame = OccupancyGrid(np.zeros((rows, cols), dtype=np.int8), self.resolution, self.origin)

    @classmethod
    def covering(cls, grid: OccupancyGrid, resolution: float = 0.1) -> PenaltyGrid:
        """An empty penalty grid over the same area as an occupancy grid."""
        xmin, xmax, ymin, ymax = grid.extent
        shape = (int(np.ceil((ymax - ymin) / resolution)), int(np.ceil((xmax - xmin) / resolution)))
        return cls(resolution, (xmin, ymin), shape)

    @property
    def shape(self) -> tuple[int, int]:
        return self._frame.shape

    @property
    def extent(self) -> tuple[float, float, float, float]:
        return self._frame.extent

    def add_failure(self, xy: ArrayLike, strength: float = DEFAULT_STRENGTH, radius: float = DEFAULT_RADIUS) -> Failure:
        """Record a failure at map-frame ``xy`` and raise beta around it; returns what was recorded."""
        x, y = (float(v) for v in np.asarray(xy, dtype=float).reshape(2))
        if not (np.isfinite(x) and np.isfinite(y)):
            raise InputError(f"failure position must be finite, got ({x}, {y})")
        if not (np.isfinite(strength) and strength >= 0):
            raise InputError(f"failure strength must be zero or positive, got {strength}")
        if not (np.isfinite(radius) and radius > 0):
            raise InputError(f"failure radius must be positive, got {radius}")
        failure = Failure((x, y), float(strength), float(radius))
        self._lay(failure)
        self.failures.append(failure)
        return failure

    def value_at(self, xy: ArrayLike) -> FloatArray:
        """beta (metres) at map-frame points (..., 2); zero off the grid."""
        rc = self._frame.cell_of(xy)
        inside = self._frame.contains(xy)
        rows, cols = self.shape
        values = self.values[np.clip(rc[..., 0], 0, rows - 1), np.clip(rc[..., 1], 0, cols - 1)]
        return np.where(inside, values, 0.0)

    def padded_over(self, extent: tuple[float, float, float, float]) -> tuple[FloatArray, int, int, int]:
        """beta on a zero-padded copy of the grid that holds every cell of a point in ``extent`` (xmin, xmax, ymin,
        ymax), raveled, with its width and the row and column of this grid's cell (0, 0) in it: the planner's
        lookup without bounds handling, equal to ``value_at`` everywhere in ``extent``."""
        rows, cols = self.shape
        r_lo, c_lo = self._frame.cell_of([extent[0], extent[2]])
        r_hi, c_hi = self._frame.cell_of([extent[1], extent[3]])
        r0, c0 = max(0, 1 - int(r_lo)), max(0, 1 - int(c_lo))
        height, width = max(rows, int(r_hi) + 2) + r0, max(cols, int(c_hi) + 2) + c0
        padded = np.zeros((height, width))
        padded[r0 : r0 + rows, c0 : c0 + cols] = self.values
        return padded.ravel(), width, r0, c0

    def _lay(self, failure: Failure) -> None:
        """Add one failure's cone to the cells within its radius."""
        (x, y), r = failure.xy, failure.radius
        lo = self._frame.cell_of([x - r, y - r])
        hi = self._frame.cell_of([x + r, y + r])
        rows, cols = self.shape
        r0, r1 = max(int(lo[0]), 0), min(int(hi[0]) + 1, rows)
        c0, c1 = max(int(lo[1]), 0), min(int(hi[1]) + 1, cols)
        if r0 >= r1 or c0 >= c1:
            return
        rr, cc = np.meshgrid(np.arange(r0, r1), np.arange(c0, c1), indexing="ij")
        centers = self._frame.center_of(np.stack([rr, cc], axis=-1))
        d = np.hypot(centers[..., 0] - x, centers[..., 1] - y)
        self.values[r0:r1, c0:c1] += failure.strength * np.clip(1.0 - d / r, 0.0, None)

    def save(self, path: str | Path) -> Path:
        """Write the grid as ``mplog.penalty`` (its frame and the failures laid on it)."""
        body = {
            "resolution": self.resolution,
            "origin": list(self.origin),
            "shape": list(self.shape),
            "failures": [{"xy": list(f.xy), "strength": f.strength, "radius": f.radius} for f in self.failures],
        }
        return write_document(path, "penalty", PENALTY_FORMAT_VERSION, body)

    @classmethod
    def load(cls, path: str | Path) -> PenaltyGrid:
        """A grid saved by ``save``; a one-line error for anything else."""
        doc = read_document(path, "penalty", PENALTY_FORMAT_VERSION)
        try:
            grid = cls(float(doc["resolution"]), tuple(doc["origin"]), tuple(doc["shape"]))
            for f in doc["failures"]:
                grid.add_failure(f["xy"], float(f["strength"]), float(f["radius"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{path}: malformed mplog.penalty file ({exc})") from None
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from None
        return grid
