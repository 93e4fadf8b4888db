"""Scenarios drawn independently of every method: seeded fault families, starts and goals, and time limits.

Scenario ``i`` of seed ``S`` is drawn from its own generator (``default_rng([S, i])``), so ``--n 10`` is the first
ten scenarios of ``--n 50``. A start and goal are accepted by a method-free check only: both stand
``CLEARANCE`` metres clear of obstacles, lie in one connected region of the world's ground-truth costmap for the
robot's disk, and an 8-connected grid A* that keeps the whole disk clear joins them within
``CHECK_EXPANSIONS`` expansions (a count, never a clock, so the same seed gives the same scenarios on any
machine and under any load). No planner under test takes part in the draw.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from mplog.errors import InputError, PlanningError
from mplog.planning.costmap import Costmap
from mplog.planning.grid_search import grid_astar
from mplog.robot import Robot
from mplog.sim.faults import NOMINAL_FRICTION, Faults, FaultSchedule
from mplog.world import World

CLEARANCE = 0.3
"""Metres between the robot's disk and the nearest obstacle at the start and the goal."""
CHECK_EXPANSIONS = 400_000
"""Grid cells the reachability check may expand (more than any built-in world's traversable cells: a route that
exists is always found)."""
MAX_DRAWS = 1000


@dataclass(frozen=True)
class FaultRanges:
    """The ranges the fault families draw from."""

    cap: tuple[float, float] = (3.0, 7.0)
    """rad/s of a capped side (the paper's 5 in the middle)."""
    tyre: tuple[float, float] = (0.85, 0.95)
    """Rolling radius scale of a soft tyre."""
    payload: tuple[float, float] = (5.0, 15.0)
    """kg, carried at base_link."""
    torque: tuple[float, float] = (0.5, 0.8)
    """Scale of the motors' torque limit (a flat battery)."""
    friction: tuple[float, float] = (0.3, 0.6)
    """Ground-wheel friction (the healthy floor's is 0.8)."""
    onset: tuple[float, float] = (5.0, 20.0)
    """Seconds into the run at which a mid-run fault starts."""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def draw_faults(family: str, rng: np.random.Generator, ranges: FaultRanges | None = None) -> tuple[Faults, str]:
    """A fault set of ``family`` drawn from ``ranges`` (the suite's by default), and its description in words."""
    r = ranges or FaultRanges()
    if family == "one side capped":
        side = str(rng.choice(["left", "right"]))
        cap = round(float(rng.uniform(*r.cap)), 2)
        return Faults.from_dict({f"{side}_speed_cap": cap}), f"{side} side capped at {cap:.2f} rad/s"
    if family == "both capped":
        cap = round(float(rng.uniform(*r.cap)), 2)
        return Faults(left_speed_cap=cap, right_speed_cap=cap), f"both sides capped at {cap:.2f} rad/s"
    if family == "soft tyres, one side":
        side = str(rng.choice(["left", "right"]))
        scale = round(float(rng.uniform(*r.tyre)), 3)
        return Faults.from_dict(_soft_side(side, scale)), f"{side} tyres at {scale:.3f} radius"
    if family == "payload":
        kg = round(float(rng.uniform(*r.payload)), 1)
        return Faults(payload_kg=kg), f"{kg:.1f} kg payload"
    if family == "flat battery":
        scale = round(float(rng.uniform(*r.torque)), 2)
        return Faults(torque_scale=scale), f"torque limit x {scale:.2f}"
    if family == "low friction":
        mu = round(float(rng.uniform(*r.friction)), 2)
        return Faults(friction=mu), f"friction {mu:.2f}"
    if family == "one side capped mid-run":
        side = str(rng.choice(["left", "right"]))
        cap = round(float(rng.uniform(*r.cap)), 2)
        start = round(float(rng.uniform(*r.onset)), 1)
        name = f"{side}_speed_cap"
        faults = Faults(schedule=(FaultSchedule(name, cap, start, ONSET_RAMP),))
        return faults, f"{side} side capped at {cap:.2f} rad/s from {start:g} s (over {ONSET_RAMP:g} s)"
    if family == "compound":
        cap_side, tyre_side = (str(s) for s in rng.choice(["left", "right"], size=2))
        cap = round(float(rng.uniform(*r.cap)), 2)
        scale = round(float(rng.uniform(*r.tyre)), 3)
        kg = round(float(rng.uniform(*r.payload)), 1)
        faults = Faults.from_dict({f"{cap_side}_speed_cap": cap, **_soft_side(tyre_side, scale), "payload_kg": kg})
        return faults, f"{cap_side} side capped at {cap:.2f} rad/s, {tyre_side} tyres at {scale:.3f}, {kg:.1f} kg"
    raise InputError(f"fault family '{family}': use one of {', '.join(FAMILY_NAMES)}")


FAMILY_NAMES = (
    "one side capped",
    "both capped",
    "soft tyres, one side",
    "payload",
    "flat battery",
    "low friction",
    "compound",
    "one side capped mid-run",
)
"""Every family ``draw_faults`` knows."""
ONSET_RAMP = 2.0
"""Seconds over which a mid-run fault comes in (a motor overheating, not a switch)."""


def _soft_side(side: str, scale: float) -> dict[str, float]:
    wheels = ("fl", "rl") if side == "left" else ("fr", "rr")
    return {f"wheel_radius_scale_{w}": scale for w in wheels}


CRUISE_SPEED = 0.5
"""m/s a healthy robot is taken to keep up over a route, for ``speed_fraction``."""
MIN_SPEED_FRACTION = 0.25


def speed_fraction(faults: Faults, robot: Robot) -> float:
    """What share of a healthy robot's progress the faulty one can still make, for scaling time limits: a capped
    side's top rim speed against ``CRUISE_SPEED`` (a cap that comes in mid-run counts as if there from the start),
    the torque scale (a flat battery), the friction against the healthy floor's; the smallest, at least
    ``MIN_SPEED_FRACTION``. Tyres and payloads count as 1."""
    caps = [c for c in (faults.left_speed_cap, faults.right_speed_cap) if c is not None]
    caps += [float(s.value) for s in faults.schedule if s.name in ("left_speed_cap", "right_speed_cap") and s.value]
    shares = [1.0, faults.torque_scale, faults.friction / NOMINAL_FRICTION]
    shares += [c * robot.wheel_radius / CRUISE_SPEED for c in caps]
    return max(MIN_SPEED_FRACTION, min(1.0, *shares))


@dataclass(frozen=True)
class Scenario:
    index: int
    world: str
    family: str
    fault: str
    """The drawn fault in words (which side, how much)."""
    faults: Faults
    start: tuple[float, float, float]
    goal: tuple[float, float]
    grid_path_length: float
    """Metres of the grid check's shortest path on the ground-truth costmap."""
    time_limit: float

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["faults"] = self.faults.to_dict()
        return d


class WorldCheck:
    """A world's ground-truth costmap for the robot's disk: draws clear points and checks routes between them."""

    def __init__(self, world: World, robot: Robot) -> None:
        self.world = world
        self.costmap = Costmap.from_world(world, robot.footprint_radius)
        self.min_clearance = robot.footprint_radius + CLEARANCE

    def free_point(self, rng: np.random.Generator) -> np.ndarray:
        xmin, xmax, ymin, ymax = self.world.bounds
        for _ in range(MAX_DRAWS):
            xy = rng.uniform([xmin, ymin], [xmax, ymax])
            if float(self.costmap.clearance_at(xy)) >= self.min_clearance:
                return xy
        raise InputError(f"world {self.world.name}: found no free point in {MAX_DRAWS} draws")

    def route(self, start: tuple[float, ...], goal: tuple[float, float]) -> float | None:
        """Metres of the grid path from ``start`` to ``goal`` for the robot's disk, or None when there is none."""
        if int(self.costmap.region_at(start[:2])) != int(self.costmap.region_at(goal)):
            return None
        try:
            return grid_astar(self.costmap, start[:2], goal, max_expansions=CHECK_EXPANSIONS).length
        except PlanningError:
            return None

    def draw_route(
        self,
        rng: np.random.Generator,
        straight: tuple[float, float] = (0.0, math.inf),
        route: tuple[float, float] = (0.0, math.inf),
    ) -> tuple[tuple[float, float, float], tuple[float, float], float]:
        """A start (uniform heading) and goal ``straight`` metres apart in a line and ``route`` metres apart along
        the grid path; the path's length."""
        for _ in range(MAX_DRAWS):
            sx, sy = self.free_point(rng)
            start = (round(float(sx), 2), round(float(sy), 2), round(float(rng.uniform(-math.pi, math.pi)), 3))
            gx, gy = self.free_point(rng)
            goal = (round(float(gx), 2), round(float(gy), 2))
            line = math.hypot(goal[0] - start[0], goal[1] - start[1])
            if not straight[0] <= line <= straight[1] or line > route[1]:
                continue
            length = self.route(start, goal)
            if length is not None and route[0] <= length <= route[1]:
                return start, goal, length
        raise InputError(f"world {self.world.name}: no reachable start and goal in {MAX_DRAWS} draws")
