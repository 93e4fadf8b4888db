"""Planning from files: the library, the map (or a world), a penalty grid in; the plan and its views out.

``plan_from_files`` is what ``mplog plan`` and ``mplog demo`` call; ``write_plan_outputs`` writes the plan
JSON and, on request, the PNG and the MCAP.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from mplog.errors import InputError
from mplog.io.jsonfile import read_json
from mplog.planning.astar import MotionPlanner, PlannerSettings
from mplog.planning.costmap import Costmap, UnknownPolicy, check_fits
from mplog.planning.penalty import PenaltyGrid
from mplog.planning.plan import Plan
from mplog.primitives.library import Library
from mplog.primitives.primitive import MotionPrimitive, load_primitives
from mplog.provenance import file_record, map_record, robot_record, world_record
from mplog.robot import Robot
from mplog.world import World


@dataclass(frozen=True)
class PlanResult:
    plan: Plan
    costmap: Costmap
    robot: Robot
    penalty: PenaltyGrid | None = None


def load_motions(path: str | Path) -> tuple[list[tuple[int, MotionPrimitive]], Robot | None]:
    """The (cluster id, primitive) pairs to plan with, and the robot the file describes (if it does).

    An ``mplog.library`` gives its enabled exemplars; an ``mplog.primitives`` file gives every primitive,
    numbered in file order.
    """
    path = Path(path)
    kind = _format_of(path)
    if kind == "mplog.primitives":
        prims, _ = load_primitives(path)
        return list(enumerate(prims)), None
    library = Library.load(path)
    pairs = library.enabled_exemplars()
    if not pairs:
        raise InputError(f"{path}: the library has no enabled clusters to plan with")
    return pairs, library.robot


def load_costmap(
    robot_radius: float,
    map_file: str | Path | None = None,
    world: str | Path | None = None,
    resolution: float = 0.05,
    unknown: UnknownPolicy = "blocked",
) -> tuple[Costmap, str]:
    """The costmap of a map_server map (``map_file``) or of a world's ground truth; and what it came from."""
    if (map_file is None) == (world is None):
        raise InputError("give either --map MAP.yaml or --world NAME (one of them)")
    if map_file is not None:
        from mplog.io.map_files import load_map

        return Costmap.from_grid(load_map(map_file), robot_radius, unknown=unknown), str(map_file)
    w = World.load(world)  # type: ignore[arg-type]
    xmin, xmax, ymin, ymax = w.bounds
    check_fits(xmax - xmin, ymax - ymin, resolution)  # before rasterising it
    return Costmap.from_grid(w.occupancy_grid(resolution), robot_radius, unknown=unknown), f"world {w.name}"


def plan_from_files(
    library: str | Path,
    goal: ArrayLike,
    start: ArrayLike = (0.0, 0.0, 0.0),
    *,
    map_file: str | Path | None = None,
    world: str | Path | None = None,
    penalty_file: str | Path | None = None,
    robot: str | Path | None = None,
    settings: PlannerSettings | None = None,
    resolution: float = 0.05,
    unknown: UnknownPolicy = "blocked",
    on_progress: Callable[[int], None] | None = None,
) -> PlanResult:
    """Plan from ``start`` to ``goal`` with a library file on a map file or a world.

    The robot (its footprint radius) is the library's own, unless ``robot`` names another; an
    ``mplog.primitives`` file carries none, so it defaults to the Jackal.
    """
    pairs, library_robot = load_motions(library)
    bot = Robot.load(robot) if robot is not None else (library_robot or Robot.load("jackal"))
    costmap, map_source = load_costmap(bot.footprint_radius, map_file, world, resolution, unknown)
    penalty = PenaltyGrid.load(penalty_file) if penalty_file is not None else None
    planner = MotionPlanner(pairs, costmap, settings)
    plan = planner.plan(start, goal, penalty=penalty, on_progress=on_progress)
    provenance = {
        "library": str(library),
        "primitives": len(pairs),
        "map": map_source,
        "robot": bot.name,
        "robot_radius": bot.footprint_radius,
        "penalty": None if penalty_file is None else str(penalty_file),
        "unknown": unknown,
        "planned_at": time.time(),
    }
    provenance["planned_on"] = {
        "world": world_record(World.load(world)) if world is not None else None,
        "map": map_record(map_file, costmap.grid) if map_file is not None else None,
        "robot": robot_record(bot),
        "library": file_record(library),
    }
    plan = replace(plan, settings={**plan.settings, **provenance})
    return PlanResult(plan=plan, costmap=costmap, robot=bot, penalty=penalty)


def write_plan_outputs(
    result: PlanResult, output: str | Path, plot: str | Path | None = None, mcap: str | Path | None = None
) -> list[Path]:
    """Write the plan JSON, and the PNG and the MCAP (expected trajectory, path, map) if asked; atomically."""
    written = [result.plan.save(output)]
    if plot is not None:
        from mplog.planning.plot import plot_plan

        written.append(plot_plan(plot, result.plan, result.costmap, result.robot.footprint, result.penalty))
    if mcap is not None:
        from mplog.io.results_mcap import write_results_mcap
        from mplog.timeseries import Trajectory

        plan = result.plan
        # Stamped from when the plan was made, as a bag's clock would be, not from 1970.
        trajectory = Trajectory(plan.times() + float(plan.settings.get("planned_at", time.time())), plan.poses())
        written.append(write_results_mcap(mcap, trajectory, np.zeros(0), np.zeros((0, 4, 4)), result.costmap.grid))
    return written


def _format_of(path: Path) -> str:
    """The ``format`` field of a JSON file, to tell libraries from primitive files."""
    doc = read_json(path)
    kind = doc.get("format") if isinstance(doc, dict) else None
    if kind not in ("mplog.library", "mplog.primitives"):
        raise InputError(
            f"{path}: is {kind or 'not an mplog file'}; --library takes an mplog.library or mplog.primitives file"
        )
    return str(kind)
