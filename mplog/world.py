"""The world a robot drives in: walls, boxes and cylinders standing on a flat floor.

One description feeds the DART collision shapes, the lidar ray caster and the ground-truth
occupancy grid, so the three can never disagree. Worlds are TOML files (``lab`` and ``open`` are
built in); walls of a rectangular room are generated from its ``[room]`` table.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mplog.errors import ConfigError
from mplog.geometry import FloatArray
from mplog.grid import FREE, OCCUPIED, OccupancyGrid
from mplog.resources import resolve_description

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


@dataclass(frozen=True)
class Box:
    """An upright box standing on the floor: centre (x, y), size (sx, sy, sz), yaw about z."""

    center: tuple[float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0


@dataclass(frozen=True)
class Cylinder:
    """An upright cylinder standing on the floor."""

    center: tuple[float, float]
    radius: float
    height: float


@dataclass(frozen=True)
class World:
    name: str
    boxes: tuple[Box, ...]
    cylinders: tuple[Cylinder, ...]
    bounds: tuple[float, float, float, float]
    """xmin, xmax, ymin, ymax of the floor that maps and plans cover."""
    description: str = ""
    source: str = field(default="", compare=False)

    @classmethod
    def load(cls, name_or_path: str | Path) -> World:
        """A built-in world by name (``lab``, ``open``) or one described by a TOML file."""
        path = resolve_description(name_or_path, "worlds")
        try:
            doc = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"world file {path}: {exc}") from None
        return cls.from_dict(doc, source=str(path))

    @classmethod
    def from_dict(cls, doc: dict[str, Any], source: str = "") -> World:
        where = source or "(inline world)"
        try:
            boxes = [
                Box(
                    center=_pair(b["center"]),
                    size=tuple(float(s) for s in b["size"]),  # type: ignore[arg-type]
                    yaw=float(b.get("yaw", 0.0)),
                )
                for b in doc.get("box", [])
            ]
            cylinders = [
                Cylinder(center=_pair(c["center"]), radius=float(c["radius"]), height=float(c["height"]))
                for c in doc.get("cylinder", [])
            ]
            room = doc.get("room")
            if room is not None:
                walls, bounds = _room_walls(room)
                boxes = walls + boxes
            else:
                bounds = tuple(float(b) for b in doc["bounds"])  # type: ignore[assignment]
            world = cls(
                name=str(doc.get("name", Path(source).stem if source else "world")),
                boxes=tuple(boxes),
                cylinders=tuple(cylinders),
                bounds=bounds,  # type: ignore[arg-type]
                description=str(doc.get("description", "")),
                source=source,
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"world {where} is incomplete or invalid: {exc}") from None
        world._validate(where)
        return world

    def _validate(self, where: str) -> None:
        for b in self.boxes:
            if len(b.size) != 3 or min(b.size) <= 0:
                raise ConfigError(f"world {where}: box at {b.center} needs three positive sizes, got {b.size}")
        for c in self.cylinders:
            if c.radius <= 0 or c.height <= 0:
                raise ConfigError(f"world {where}: cylinder at {c.center} needs positive radius and height")
        xmin, xmax, ymin, ymax = self.bounds
        if not (xmin < xmax and ymin < ymax):
            raise ConfigError(f"world {where}: bounds {self.bounds} are empty")

    def occupancy_grid(self, resolution: float = 0.05, margin: float = 0.0) -> OccupancyGrid:
        """The ground-truth grid: a cell is occupied where any obstacle overlaps it (conservative)."""
        xmin, xmax, ymin, ymax = self.bounds
        cols = int(np.ceil((xmax - xmin + 2 * margin) / resolution))
        rows = int(np.ceil((ymax - ymin + 2 * margin) / resolution))
        grid = OccupancyGrid(np.zeros((rows, cols), dtype=np.int8), resolution, (xmin - margin, ymin - margin))
        occupied = self.overlaps_square(grid.cell_centers(), 0.5 * resolution)
        data = np.where(occupied, OCCUPIED, FREE).astype(np.int8)
        return OccupancyGrid(data, resolution, grid.origin)

    def overlaps_square(self, xy: ArrayLike, half: float) -> np.ndarray:
        """Whether axis-aligned squares of half-width ``half`` centred at points (..., 2) touch an obstacle."""
        xy = np.asarray(xy, dtype=float)
        hit = np.zeros(xy.shape[:-1], dtype=bool)
        for b in self.boxes:
            c, s = np.cos(b.yaw), np.sin(b.yaw)
            dx, dy = xy[..., 0] - b.center[0], xy[..., 1] - b.center[1]
            lx, ly = c * dx + s * dy, -s * dx + c * dy
            # The square, seen from the box's frame, reaches this far along the box's axes.
            reach = half * (abs(c) + abs(s))
            hit |= (np.abs(lx) <= 0.5 * b.size[0] + reach) & (np.abs(ly) <= 0.5 * b.size[1] + reach)
        for cyl in self.cylinders:
            dx = np.maximum(np.abs(xy[..., 0] - cyl.center[0]) - half, 0.0)
            dy = np.maximum(np.abs(xy[..., 1] - cyl.center[1]) - half, 0.0)
            hit |= dx * dx + dy * dy <= cyl.radius * cyl.radius
        return hit

    def ray_cast(self, origins: ArrayLike, directions: ArrayLike, max_range: float) -> FloatArray:
        """Distance along each ray (N, 3 origins and unit directions) to the first surface, the floor
        included; ``inf`` where nothing is hit within ``max_range``."""
        o = np.asarray(origins, dtype=float).reshape(-1, 3)
        d = np.asarray(directions, dtype=float).reshape(-1, 3)
        o = np.broadcast_to(o, d.shape) if o.shape[0] == 1 else o
        best = np.full(d.shape[0], np.inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            floor = np.where(d[:, 2] < 0, -o[:, 2] / d[:, 2], np.inf)
            np.minimum(best, np.where(floor > 0, floor, np.inf), out=best)
            for b in self.boxes:
                np.minimum(best, _ray_box(o, d, b), out=best)
            for cyl in self.cylinders:
                np.minimum(best, _ray_cylinder(o, d, cyl), out=best)
        best[best > max_range] = np.inf
        return best


def _pair(value: Any) -> tuple[float, float]:
    x, y = (float(v) for v in value)
    return x, y


def _room_walls(room: dict[str, Any]) -> tuple[list[Box], tuple[float, float, float, float]]:
    """Four wall boxes whose inner faces enclose ``size`` around ``center``, and the room's bounds."""
    cx, cy = _pair(room.get("center", (0.0, 0.0)))
    sx, sy = _pair(room["size"])
    h = float(room.get("wall_height", 2.0))
    th = float(room.get("wall_thickness", 0.1))
    walls = [
        Box((cx + 0.5 * (sx + th), cy), (th, sy + 2 * th, h)),
        Box((cx - 0.5 * (sx + th), cy), (th, sy + 2 * th, h)),
        Box((cx, cy + 0.5 * (sy + th)), (sx, th, h)),
        Box((cx, cy - 0.5 * (sy + th)), (sx, th, h)),
    ]
    bounds = (cx - 0.5 * sx - th, cx + 0.5 * sx + th, cy - 0.5 * sy - th, cy + 0.5 * sy + th)
    return walls, bounds


def _ray_box(o: FloatArray, d: FloatArray, box: Box) -> FloatArray:
    """Entry distance of rays into an upright box (slab method in the box's frame)."""
    c, s = np.cos(box.yaw), np.sin(box.yaw)
    ox, oy = o[:, 0] - box.center[0], o[:, 1] - box.center[1]
    lo = np.stack([c * ox + s * oy, -s * ox + c * oy, o[:, 2]], axis=1)
    ld = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]], axis=1)
    lower = np.array([-0.5 * box.size[0], -0.5 * box.size[1], 0.0])
    upper = np.array([0.5 * box.size[0], 0.5 * box.size[1], box.size[2]])
    t1 = (lower - lo) / ld
    t2 = (upper - lo) / ld
    t_near = np.nanmax(np.minimum(t1, t2), axis=1)
    t_far = np.nanmin(np.maximum(t1, t2), axis=1)
    hit = (t_near <= t_far) & (t_near > 0)
    return np.where(hit, t_near, np.inf)


def _ray_cylinder(o: FloatArray, d: FloatArray, cyl: Cylinder) -> FloatArray:
    """Entry distance of rays into an upright cylinder: its side, or its top for rays from above."""
    ox, oy = o[:, 0] - cyl.center[0], o[:, 1] - cyl.center[1]
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = 2.0 * (ox * d[:, 0] + oy * d[:, 1])
    cc = ox * ox + oy * oy - cyl.radius**2
    disc = b * b - 4.0 * a * cc
    t_side = (-b - np.sqrt(np.where(disc >= 0, disc, np.nan))) / (2.0 * a)
    z_side = o[:, 2] + t_side * d[:, 2]
    side = np.where((t_side > 0) & (z_side >= 0) & (z_side <= cyl.height), t_side, np.inf)
    t_top = (cyl.height - o[:, 2]) / d[:, 2]
    tx, ty = ox + t_top * d[:, 0], oy + t_top * d[:, 1]
    top_ok = (t_top > 0) & (o[:, 2] > cyl.height) & (tx * tx + ty * ty <= cyl.radius**2)
    top = np.where(top_ok, t_top, np.inf)
    return np.fmin(side, top)
