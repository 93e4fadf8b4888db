"""Terrain on a world's floor: ramps the robot can drive over and floor patches with their own friction.

A ramp is a prism standing on the floor: seen from its side, it rises at ``slope_deg`` over ``length``
metres (horizontal), runs flat for ``top`` metres (0: a ridge) and comes down again over ``length``; it
is ``width`` wide, centred at ``center`` and turned by ``yaw`` (its rising direction). Its two ends meet
the floor; its two long sides are open drop-offs where they stand higher than a robot can step.

A patch is a rectangle of floor (wet, grass, ice) whose friction coefficient replaces the floor's.

Both are pure geometry here (heights, ray entry, what a footprint touches); ``mplog.world`` puts them in
a world and ``mplog.sim.terrain`` gives them to DART.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mplog.geometry import FloatArray

MAX_RAMP_SLOPE_DEG = 30.0
"""No ramp in a world file may be steeper than this (a wheeled ground robot's terrain, not a wall)."""
MAX_SLOPE_DEG = 20.0
"""Default steepest ramp the ground-truth grid treats as traversable (steeper ones are obstacles)."""
MAX_STEP = 0.03
"""Default metres a robot may step up or down: a ramp's side higher than this is a drop-off."""


@dataclass(frozen=True)
class Ramp:
    center: tuple[float, float]
    length: float
    """Horizontal metres of each incline (up, and down again)."""
    width: float
    slope_deg: float
    yaw: float = 0.0
    """Direction the ramp rises in, radians about z."""
    top: float = 0.0
    """Metres of flat top between the inclines."""

    @property
    def slope(self) -> float:
        """Radians."""
        return math.radians(self.slope_deg)

    @property
    def height(self) -> float:
        """Metres of the top above the floor."""
        return self.length * math.tan(self.slope)

    @property
    def run(self) -> float:
        """Horizontal metres from end to end."""
        return 2.0 * self.length + self.top

    def local(self, xy: FloatArray) -> tuple[FloatArray, FloatArray]:
        """World points (..., 2) in the ramp's frame: along its rise ``u`` (0 at the centre) and across ``v``."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = xy[..., 0] - self.center[0], xy[..., 1] - self.center[1]
        return c * dx + s * dy, -s * dx + c * dy

    def surface_height(self, u: FloatArray) -> FloatArray:
        """Height of the surface above the floor at ``u`` along the ramp (ignoring the width)."""
        t = math.tan(self.slope)
        rise = (0.5 * self.run - np.abs(u)) * t
        return np.clip(np.minimum(rise, self.height), 0.0, None)

    def covers(self, xy: FloatArray) -> np.ndarray:
        u, v = self.local(np.asarray(xy, dtype=float))
        return (np.abs(u) <= 0.5 * self.run) & (np.abs(v) <= 0.5 * self.width)

    def heights(self, xy: FloatArray) -> FloatArray:
        """Surface height at world points (..., 2), 0 off the ramp."""
        u, v = self.local(np.asarray(xy, dtype=float))
        inside = (np.abs(u) <= 0.5 * self.run) & (np.abs(v) <= 0.5 * self.width)
        return np.where(inside, self.surface_height(u), 0.0)

    def corners(self) -> FloatArray:
        """The footprint's four corners (4, 2) in the world."""
        return _rectangle_corners(self.center, (self.run, self.width), self.yaw)

    def planes(self) -> tuple[FloatArray, FloatArray]:
        """The prism as half-spaces ``n . p <= d`` in its frame (u, v, z): outward normals (5, 3) and offsets
        (5,), in the order bottom, side -v, side +v, rising incline, falling incline, and the top where it has one."""
        t = math.tan(self.slope)
        half_run, half_w = 0.5 * self.run, 0.5 * self.width
        normals = [(0.0, 0.0, -1.0), (0.0, -1.0, 0.0), (0.0, 1.0, 0.0), (-t, 0.0, 1.0), (t, 0.0, 1.0)]
        offsets = [0.0, half_w, half_w, t * half_run, t * half_run]
        if self.top > 0.0:
            normals.append((0.0, 0.0, 1.0))
            offsets.append(self.height)
        n = np.array(normals)
        scale = np.linalg.norm(n, axis=1)
        return n / scale[:, None], np.array(offsets) / scale

    def ray_entry(self, o: FloatArray, d: FloatArray) -> FloatArray:
        """Entry distance of rays (N, 3 origins and directions, world frame) into the prism; ``inf`` for a miss
        (Cyrus-Beck clipping against its half-spaces)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        ox, oy = o[:, 0] - self.center[0], o[:, 1] - self.center[1]
        lo = np.stack([c * ox + s * oy, -s * ox + c * oy, o[:, 2]], axis=1)
        ld = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]], axis=1)
        normals, offsets = self.planes()
        t_near = np.full(o.shape[0], -np.inf)
        t_far = np.full(o.shape[0], np.inf)
        outside = np.zeros(o.shape[0], dtype=bool)
        for n, off in zip(normals, offsets, strict=True):
            denom = ld @ n
            gap = off - lo @ n
            with np.errstate(divide="ignore", invalid="ignore"):
                t = gap / denom
            entering, leaving = denom < 0, denom > 0
            t_near = np.where(entering, np.maximum(t_near, t), t_near)
            t_far = np.where(leaving, np.minimum(t_far, t), t_far)
            outside |= (denom == 0) & (gap < 0)
        return np.where(~outside & (t_near <= t_far) & (t_near > 0), t_near, np.inf)

    def normals_at(self, hit: FloatArray) -> FloatArray:
        """Outward unit normals (M, 3) in the world at surface points (M, 3): of the face the point is nearest."""
        u, v = self.local(hit[:, :2])
        local = np.stack([u, v, hit[:, 2]], axis=1)
        normals, offsets = self.planes()
        face = np.argmin(np.abs(offsets[None, :] - local @ normals.T), axis=1)
        n = normals[face]
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.stack([c * n[:, 0] - s * n[:, 1], s * n[:, 0] + c * n[:, 1], n[:, 2]], axis=1)

    def touches_obstacle(self, xy: FloatArray, half: float, max_slope_deg: float, max_step: float) -> np.ndarray:
        """Whether axis-aligned squares (half-width ``half``, centres (..., 2)) touch a part of the ramp a robot
        within those limits cannot drive on: all of it if it is too steep, else its open sides where they stand
        higher than ``max_step``."""
        u, v = self.local(xy)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        reach = half * (abs(c) + abs(s))
        if self.slope_deg > max_slope_deg:
            return (np.abs(u) <= 0.5 * self.run + reach) & (np.abs(v) <= 0.5 * self.width + reach)
        if self.height <= max_step:
            return np.zeros(u.shape, dtype=bool)
        # The side stands higher than a step wherever the surface does: |u| below this.
        high = 0.5 * self.run - max_step / math.tan(self.slope)
        # (The side is a line: a nanometre keeps a line on a cell border in the cells of both sides.)
        return (np.abs(u) <= high + reach) & (np.abs(np.abs(v) - 0.5 * self.width) <= reach + 1e-9)


@dataclass(frozen=True)
class Patch:
    center: tuple[float, float]
    size: tuple[float, float]
    friction: float
    """Coulomb friction coefficient of the patch's surface."""
    yaw: float = 0.0
    name: str = ""
    """What the floor is there (``wet``, ``grass``, ``ice``): for people, not for the physics."""

    def covers(self, xy: FloatArray) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = xy[..., 0] - self.center[0], xy[..., 1] - self.center[1]
        return (np.abs(c * dx + s * dy) <= 0.5 * self.size[0]) & (np.abs(-s * dx + c * dy) <= 0.5 * self.size[1])

    def corners(self) -> FloatArray:
        return _rectangle_corners(self.center, self.size, self.yaw)


def rectangles_overlap(a: FloatArray, b: FloatArray) -> bool:
    """Whether two rectangles given by their corners (4, 2), in order around, overlap (separating axes)."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        for ex, ey in edges[:2]:
            axis = np.array([-ey, ex])
            pa, pb = a @ axis, b @ axis
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


def _rectangle_corners(center: tuple[float, float], size: tuple[float, float], yaw: float) -> FloatArray:
    hx, hy = 0.5 * size[0], 0.5 * size[1]
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    c, s = math.cos(yaw), math.sin(yaw)
    return local @ np.array([[c, s], [-s, c]]) + np.asarray(center)
