"""The world a robot drives in: walls, boxes and cylinders standing on a floor, with ramps and floor
patches of their own friction (``mplog.terrain``).

One description feeds the DART collision shapes, the lidar ray caster and the ground-truth
occupancy grid, so the three can never disagree. Worlds are TOML files (``lab``, ``open`` and ``yard``
are built in); walls of a rectangular room are generated from its ``[room]`` table. A map_server map
(``map.yaml``, such as ``mplog extract`` writes) is a world too: its occupied cells become boxes standing
``MAP_OBSTACLE_HEIGHT`` high (runs of cells merged into rectangles, so a room's walls are a few boxes),
its unknown cells open floor, and its ``note`` says so.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mplog.errors import ConfigError
from mplog.geometry import FloatArray
from mplog.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from mplog.resources import resolve_description
from mplog.terrain import MAX_RAMP_SLOPE_DEG, MAX_SLOPE_DEG, MAX_STEP, Patch, Ramp, rectangles_overlap

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


MAP_OBSTACLE_HEIGHT = 1.0
"""Metres: how tall a map's occupied cells stand as obstacles (above a planar lidar and most robots)."""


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
    ramps: tuple[Ramp, ...] = ()
    patches: tuple[Patch, ...] = ()
    description: str = ""
    source: str = field(default="", compare=False)
    note: str = field(default="", compare=False)
    """What a user should be told about where this world came from ("" for a described one)."""

    @classmethod
    def load(cls, name_or_path: str | Path) -> World:
        """A built-in world by name (``lab``, ``open``, ``yard``), one described by a TOML file, or a map_server
        ``map.yaml`` whose occupied cells become obstacles (``from_grid``)."""
        if Path(name_or_path).suffix.lower() in (".yaml", ".yml"):
            from mplog.io.map_files import load_map

            return cls.from_grid(load_map(name_or_path), Path(name_or_path).stem, source=str(name_or_path))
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
            ramps = [
                Ramp(
                    center=_pair(r["center"]),
                    length=float(r["length"]),
                    width=float(r["width"]),
                    slope_deg=float(r["slope_deg"]),
                    yaw=float(r.get("yaw", 0.0)),
                    top=float(r.get("top", 0.0)),
                )
                for r in doc.get("ramp", [])
            ]
            patches = [
                Patch(
                    center=_pair(p["center"]),
                    size=_pair(p["size"]),
                    friction=float(p["friction"]),
                    yaw=float(p.get("yaw", 0.0)),
                    name=str(p.get("name", "")),
                )
                for p in doc.get("patch", [])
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
                bounds=bounds,
                ramps=tuple(ramps),
                patches=tuple(patches),
                description=str(doc.get("description", "")),
                source=source,
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"world {where} is incomplete or invalid: {exc}") from None
        world._validate(where)
        return world

    @classmethod
    def from_grid(cls, grid: OccupancyGrid, name: str, source: str = "", height: float = MAP_OBSTACLE_HEIGHT) -> World:
        """The world of an occupancy map: its occupied cells as boxes ``height`` tall, over the map's extent."""
        boxes = occupied_boxes(grid, height)
        cells = int(np.count_nonzero(grid.data == OCCUPIED))
        unknown = int(np.count_nonzero(grid.data == UNKNOWN))
        note = (
            f"world from the map {source or name}: its {cells} occupied cells are static obstacles "
            f"({len(boxes)} boxes, {height:g} m tall); its {unknown} unknown cells are open floor"
        )
        world = cls(
            name=name,
            boxes=tuple(boxes),
            cylinders=(),
            bounds=grid.extent,
            description=f"the occupied cells of {Path(source).name or name} as obstacles",
            source=source,
            note=note,
        )
        world._validate(source or name)
        return world

    def to_dict(self) -> dict[str, Any]:
        """The world as a TOML-like document (walls as plain boxes) that ``from_dict`` reads back, for bags
        and reports to carry the exact truth."""
        return {
            "name": self.name,
            "description": self.description,
            "bounds": list(self.bounds),
            "box": [{"center": list(b.center), "size": list(b.size), "yaw": b.yaw} for b in self.boxes],
            "cylinder": [{"center": list(c.center), "radius": c.radius, "height": c.height} for c in self.cylinders],
            "ramp": [
                {"center": list(r.center), "length": r.length, "width": r.width, "slope_deg": r.slope_deg}
                | {"yaw": r.yaw, "top": r.top}
                for r in self.ramps
            ],
            "patch": [
                {"center": list(p.center), "size": list(p.size), "friction": p.friction, "yaw": p.yaw, "name": p.name}
                for p in self.patches
            ],
        }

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
        for r in self.ramps:
            at = f"world {where}: ramp at {r.center}"
            if not all(np.isfinite(x) for x in (r.length, r.width, r.slope_deg, r.yaw, r.top)):
                raise ConfigError(f"{at} has a non-finite size, slope, yaw or top")
            if r.length <= 0 or r.width <= 0 or r.top < 0:
                raise ConfigError(f"{at} needs a positive length and width and a top of 0 or more")
            if not 0 < r.slope_deg <= MAX_RAMP_SLOPE_DEG:
                raise ConfigError(
                    f"{at}: slope {r.slope_deg:g} degrees is outside (0, {MAX_RAMP_SLOPE_DEG:g}]; "
                    "a ramp for a wheeled robot rises 3 to 15 degrees"
                )
        for p in self.patches:
            at = f"world {where}: patch {p.name or ''} at {p.center}".replace("  ", " ")
            if not (np.isfinite(p.friction) and p.friction >= 0):
                raise ConfigError(f"{at}: friction {p.friction:g} must be zero or positive (ice is about 0.1)")
            if not (min(p.size) > 0 and np.isfinite(p.yaw)):
                raise ConfigError(f"{at} needs two positive sizes, got {p.size}")
            for r in self.ramps:
                if rectangles_overlap(p.corners(), r.corners()):
                    raise ConfigError(f"{at} overlaps the ramp at {r.center}: patches lie on the flat floor")

    def occupancy_grid(
        self,
        resolution: float = 0.05,
        margin: float = 0.0,
        max_slope_deg: float = MAX_SLOPE_DEG,
        max_step: float = MAX_STEP,
    ) -> OccupancyGrid:
        """The ground-truth grid: a cell is occupied where any obstacle overlaps it (conservative); a ramp
        counts as an obstacle where a robot that climbs ``max_slope_deg`` and steps ``max_step`` metres cannot
        drive (see ``overlaps_square``)."""
        xmin, xmax, ymin, ymax = self.bounds
        cols = int(np.ceil((xmax - xmin + 2 * margin) / resolution))
        rows = int(np.ceil((ymax - ymin + 2 * margin) / resolution))
        grid = OccupancyGrid(np.zeros((rows, cols), dtype=np.int8), resolution, (xmin - margin, ymin - margin))
        occupied = self.overlaps_square(grid.cell_centers(), 0.5 * resolution, max_slope_deg, max_step)
        data = np.where(occupied, OCCUPIED, FREE).astype(np.int8)
        return OccupancyGrid(data, resolution, grid.origin)

    def overlaps_square(
        self, xy: ArrayLike, half: float, max_slope_deg: float = MAX_SLOPE_DEG, max_step: float = MAX_STEP
    ) -> np.ndarray:
        """Whether axis-aligned squares of half-width ``half`` centred at points (..., 2) touch an obstacle:
        a box, a cylinder, a ramp steeper than ``max_slope_deg`` or a ramp's open side where it stands higher
        than ``max_step`` (a drop-off)."""
        xy = np.asarray(xy, dtype=float)
        hit = np.zeros(xy.shape[:-1], dtype=bool)
        for r in self.ramps:
            hit |= r.touches_obstacle(xy, half, max_slope_deg, max_step)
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

    def ground_height(self, xy: ArrayLike) -> FloatArray:
        """Height of the ground (the floor, or a ramp's surface) at points (..., 2)."""
        xy = np.asarray(xy, dtype=float)
        height = np.zeros(xy.shape[:-1])
        for r in self.ramps:
            np.maximum(height, r.heights(xy), out=height)
        return height

    def friction_at(self, points_xy: ArrayLike) -> FloatArray:
        """The friction coefficient (N,) of the floor patch covering each point (N, 2), NaN where none does (the
        floor's own friction applies there); where patches overlap, the one listed last."""
        xy = np.asarray(points_xy, dtype=float).reshape(-1, 2)
        mu = np.full(xy.shape[0], np.nan)
        for p in self.patches:
            mu[p.covers(xy)] = p.friction
        return mu

    def ray_cast(self, origins: ArrayLike, directions: ArrayLike, max_range: float) -> FloatArray:
        """Distance along each ray (N, 3 origins and unit directions) to the first surface, the floor
        included; ``inf`` where nothing is hit within ``max_range``."""
        return self._cast(origins, directions, max_range)[0]

    def ray_hits(self, origins: ArrayLike, directions: ArrayLike, max_range: float) -> RayHits:
        """Like ``ray_cast``, and also what each ray hit and the surface normal there (for lidar intensity)."""
        ranges, surface, o, d = self._cast(origins, directions, max_range)
        normal = np.zeros_like(d)
        normal[surface == FLOOR, 2] = 1.0
        n_boxes = len(self.boxes)
        for k in np.unique(surface[surface > FLOOR]):
            rays = np.flatnonzero(surface == k)
            hit = o[rays] + ranges[rays, None] * d[rays]
            if k <= n_boxes:
                normal[rays] = _box_normal(hit, self.boxes[k - 1])
            elif k < self.first_ramp:
                normal[rays] = _cylinder_normal(hit, self.cylinders[k - 1 - n_boxes])
            else:
                normal[rays] = self.ramps[k - self.first_ramp].normals_at(hit)
        return RayHits(ranges, normal, surface)

    @property
    def first_ramp(self) -> int:
        """Surface id of the first ramp (``NOTHING``, ``FLOOR``, boxes, cylinders, then ramps)."""
        return 1 + len(self.boxes) + len(self.cylinders)

    def _cast(
        self, origins: ArrayLike, directions: ArrayLike, max_range: float
    ) -> tuple[FloatArray, NDArray[np.int64], FloatArray, FloatArray]:
        """Ranges and surface ids of the first hits, with the rays as (N, 3) arrays."""
        d = np.asarray(directions, dtype=float).reshape(-1, 3)
        o = np.asarray(origins, dtype=float).reshape(-1, 3)
        o = np.broadcast_to(o, d.shape) if o.shape[0] == 1 else o
        best = np.full(d.shape[0], np.inf)
        surface = np.full(d.shape[0], NOTHING, dtype=np.int64)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            inv_dz = 1.0 / d[:, 2]
            floor = -o[:, 2] * inv_dz
            _keep_nearer(best, surface, np.where((floor > 0) & (d[:, 2] < 0), floor, np.inf), FLOOR)
            for k, b in enumerate(self.boxes, start=1):
                _keep_nearer(best, surface, _ray_box(o, d, inv_dz, b), k)
            for k, cyl in enumerate(self.cylinders, start=1 + len(self.boxes)):
                _keep_nearer(best, surface, _ray_cylinder(o, d, inv_dz, cyl), k)
            for k, ramp in enumerate(self.ramps, start=self.first_ramp):
                _keep_nearer(best, surface, ramp.ray_entry(o, d), k)
        missed = best > max_range
        best[missed] = np.inf
        surface[missed] = NOTHING
        return best, surface, o, d


_INSET = 2e-6
"""Metres a map's box is narrower than its cells: touching counts as overlapping, so without it the ground-truth
grid at the map's own resolution would grow every obstacle by a cell."""


def occupied_boxes(grid: OccupancyGrid, height: float = MAP_OBSTACLE_HEIGHT) -> list[Box]:
    """The occupied cells of ``grid`` as few axis-aligned boxes: each row's runs of occupied cells, merged with the
    same run in the rows above while it continues (one pass over the cells)."""
    occupied = grid.data == OCCUPIED
    rows = occupied.shape[0]
    res, (x0, y0) = grid.resolution, grid.origin
    boxes: list[Box] = []
    started: dict[tuple[int, int], int] = {}  # open rectangles: (first col, last col + 1) -> first row

    def close(run: tuple[int, int], first_row: int, end_row: int) -> None:
        (c0, c1), r0 = run, first_row
        center = (x0 + 0.5 * (c0 + c1) * res, y0 + 0.5 * (r0 + end_row) * res)
        boxes.append(Box(center, ((c1 - c0) * res - _INSET, (end_row - r0) * res - _INSET, height)))

    for r in range(rows + 1):
        runs: set[tuple[int, int]] = set()
        if r < rows:
            edges = np.flatnonzero(np.diff(np.concatenate([[0], occupied[r].astype(np.int8), [0]])))
            runs = {(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)}
        for run in [run for run in started if run not in runs]:
            close(run, started.pop(run), r)
        for run in runs - started.keys():
            started[run] = r
    return sorted(boxes, key=lambda b: (b.center[1], b.center[0]))


NOTHING = -1
"""Surface id of a ray that hit nothing within range; ``FLOOR`` is 0, box ``i`` is ``1 + i``, cylinder
``j`` is ``1 + len(boxes) + j`` and ramp ``k`` is ``World.first_ramp + k``."""
FLOOR = 0


@dataclass(frozen=True)
class RayHits:
    """First hits of rays: ``range`` (N,) (``inf`` for none), unit ``normal`` (N, 3) of the surface hit
    (zero for none; box faces, cylinder sides and ramp faces point outwards, the floor and tops up) and
    ``surface`` (N,) ids as ``NOTHING``, ``FLOOR``, boxes, cylinders, then ramps."""

    range: FloatArray
    normal: FloatArray
    surface: NDArray[np.int64]


def _keep_nearer(best: FloatArray, surface: NDArray[np.int64], t: FloatArray, k: int) -> None:
    nearer = t < best
    best[nearer] = t[nearer]
    surface[nearer] = k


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


def _ray_box(o: FloatArray, d: FloatArray, inv_dz: FloatArray, box: Box) -> FloatArray:
    """Entry distance of rays into an upright box (slab method in the box's frame, one axis at a time)."""
    hx, hy = 0.5 * box.size[0], 0.5 * box.size[1]
    ox, oy = o[:, 0] - box.center[0], o[:, 1] - box.center[1]
    dx, dy = d[:, 0], d[:, 1]
    if box.yaw != 0.0:
        c, s = np.cos(box.yaw), np.sin(box.yaw)
        ox, oy = c * ox + s * oy, c * oy - s * ox
        dx, dy = c * dx + s * dy, c * dy - s * dx
    t_near = np.full(o.shape[0], -np.inf)
    t_far = np.full(o.shape[0], np.inf)
    for lo, hi, start, inv in ((-hx, hx, ox, 1.0 / dx), (-hy, hy, oy, 1.0 / dy), (0.0, box.size[2], o[:, 2], inv_dz)):
        t1 = (lo - start) * inv
        t2 = (hi - start) * inv
        # fmax/fmin skip the NaN of a ray lying exactly in a slab's face plane (0 * inf).
        np.fmax(t_near, np.minimum(t1, t2), out=t_near)
        np.fmin(t_far, np.maximum(t1, t2), out=t_far)
    return np.where((t_near <= t_far) & (t_near > 0), t_near, np.inf)


def _ray_cylinder(o: FloatArray, d: FloatArray, inv_dz: FloatArray, cyl: Cylinder) -> FloatArray:
    """Entry distance of rays into an upright cylinder: its side, or its top for rays from above."""
    ox, oy = o[:, 0] - cyl.center[0], o[:, 1] - cyl.center[1]
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = ox * d[:, 0] + oy * d[:, 1]
    cc = ox * ox + oy * oy - cyl.radius**2
    disc = b * b - a * cc
    t_side = (-b - np.sqrt(np.where(disc >= 0, disc, np.nan))) / a
    z_side = o[:, 2] + t_side * d[:, 2]
    side = np.where((t_side > 0) & (z_side >= 0) & (z_side <= cyl.height), t_side, np.inf)
    t_top = (cyl.height - o[:, 2]) * inv_dz
    tx, ty = ox + t_top * d[:, 0], oy + t_top * d[:, 1]
    top_ok = (t_top > 0) & (o[:, 2] > cyl.height) & (tx * tx + ty * ty <= cyl.radius**2)
    return np.fmin(side, np.where(top_ok, t_top, np.inf))


def _box_normal(hit: FloatArray, box: Box) -> FloatArray:
    """Outward normals of an upright box at surface points (M, 3): the face the point lies closest to."""
    c, s = np.cos(box.yaw), np.sin(box.yaw)
    px, py = hit[:, 0] - box.center[0], hit[:, 1] - box.center[1]
    lx, ly = c * px + s * py, c * py - s * px
    gaps = np.stack(
        [0.5 * box.size[0] - np.abs(lx), 0.5 * box.size[1] - np.abs(ly), np.abs(box.size[2] - hit[:, 2])], axis=1
    )
    face = np.argmin(gaps, axis=1)
    nx = np.where(face == 0, np.sign(lx), 0.0)
    ny = np.where(face == 1, np.sign(ly), 0.0)
    return np.stack([c * nx - s * ny, s * nx + c * ny, (face == 2).astype(float)], axis=1)


def _cylinder_normal(hit: FloatArray, cyl: Cylinder) -> FloatArray:
    """Outward normals of an upright cylinder at surface points (M, 3): radial on the side, up on the top."""
    rx, ry = hit[:, 0] - cyl.center[0], hit[:, 1] - cyl.center[1]
    radial = np.hypot(rx, ry)
    top = np.abs(hit[:, 2] - cyl.height) < np.abs(radial - cyl.radius)
    scale = np.where(top, 0.0, 1.0 / np.maximum(radial, 1e-12))
    return np.stack([rx * scale, ry * scale, top.astype(float)], axis=1)
