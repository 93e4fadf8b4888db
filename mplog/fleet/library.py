"""``mplog fleet library``: one motion primitive library per robot from all its logs, and the fleet's.

Each robot's primitives from every log of the fleet folder are clustered together (``build_library``:
affinity propagation, two-stage above its size limit, so 1e5 MPs are fine); each log stays named in the
library's sources and each member keeps the bag it came from. ``--shared`` also clusters every robot's
primitives into one library: only meaningful for robots of one model.
"""

from __future__ import annotations

from pathlib import Path

from mplog.errors import InputError
from mplog.fleet.store import LOGS, fleet_folder, read_index
from mplog.primitives.cluster import ClusterSettings, build_library
from mplog.primitives.library import Library, source_record
from mplog.primitives.primitive import MotionPrimitive, load_primitives
from mplog.robot import Robot


def robot_primitives(fleet_dir: Path) -> dict[str, tuple[list[MotionPrimitive], list[dict]]]:
    """Per robot, its primitives from every log and one source record per log."""
    out: dict[str, tuple[list[MotionPrimitive], list[dict]]] = {}
    for name, entry in read_index(fleet_folder(fleet_dir)).items():
        path = fleet_dir / LOGS / name / "primitives.json"
        if not path.is_file():
            continue
        primitives, metadata = load_primitives(path)
        mine, sources = out.setdefault(entry["robot"], ([], []))
        mine.extend(primitives)
        sources.append({**source_record(path, primitives, metadata), "robot": entry["robot"]})
    return out


def fleet_libraries(
    fleet_dir: Path, output: Path, robot: Robot, settings: ClusterSettings, shared: bool = False
) -> dict[str, Library]:
    """Write ``output/ROBOT.json`` per robot (and ``output/fleet.json`` with ``shared``); the libraries by name."""
    per_robot = robot_primitives(fleet_dir)
    if not any(len(p) >= 2 for p, _ in per_robot.values()):
        raise InputError(f"{fleet_dir}: no robot has two motion primitives to cluster")
    libraries = {
        name: build_library(p, settings, robot, s) for name, (p, s) in sorted(per_robot.items()) if len(p) >= 2
    }
    if shared:
        every = [mp for p, _ in per_robot.values() for mp in p]
        libraries["fleet"] = build_library(every, settings, robot, [r for _, s in per_robot.values() for r in s])
    for name, library in libraries.items():
        library.save(output / f"{name}.json")
    return libraries
