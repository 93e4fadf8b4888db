"""What a plan or a run was made on (world or map, robot, library), with content hashes, and the checks that a
plan is replayed on the same.

A record names the input and hashes its content: a world or a robot by its description (so the same world
read from another path matches, and a changed file does not), a map or a library by its file's bytes. A
plan keeps its world and robot descriptions whole, so ``mplog verify`` replays it in exactly those even
when the files have moved; a world or robot given on the command line must hash the same, or verify refuses.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from mplog.errors import InputError
from mplog.grid import OccupancyGrid
from mplog.robot import Robot
from mplog.world import World


def content_hash(doc: Any) -> str:
    """sha256 of a JSON-able description, independent of key order."""
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


def file_hash(*paths: str | Path) -> str:
    """sha256 of the files' bytes, in order."""
    h = hashlib.sha256()
    for p in paths:
        h.update(Path(p).read_bytes())
    return h.hexdigest()


def code_hash() -> str:
    """sha256 of every Python source file of the installed mplog package (path and bytes, in path order): what a
    cached experiment result must match to be reused, so a change to the code re-runs it."""
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def world_record(world: World) -> dict[str, Any]:
    doc = world.to_dict()
    return {"name": world.name, "source": world.source, "sha256": content_hash(doc), "description": doc}


def robot_record(robot: Robot) -> dict[str, Any]:
    doc = robot.to_dict()
    return {"name": robot.name, "source": robot.source, "sha256": content_hash(doc), "description": doc}


def file_record(path: str | Path) -> dict[str, Any]:
    """A file input (a library) by absolute path and content."""
    return {"path": str(Path(path).resolve()), "sha256": file_hash(path)}


def map_record(path: str | Path, grid: OccupancyGrid) -> dict[str, Any]:
    """A map file by absolute path and by what it holds (cells, resolution, origin)."""
    h = hashlib.sha256(grid.data.tobytes())
    h.update(json.dumps([list(grid.data.shape), grid.resolution, list(grid.origin)]).encode())
    return {"path": str(Path(path).resolve()), "sha256": h.hexdigest()}


def short(record: dict[str, Any]) -> dict[str, Any]:
    """The record without the whole description: for runs, which name what they ran on."""
    return {k: v for k, v in record.items() if k != "description"}


def replay_world(plan_file: str | Path, planned_on: dict[str, Any], given: str | None) -> World:
    """The world to replay a plan in: the one it records, or ``given`` if that is the same world."""
    recorded = planned_on.get("world")
    if given is None:
        if recorded is not None:
            return World.from_dict(recorded["description"], source=recorded.get("source", ""))
        if planned_on.get("map") is not None:
            raise InputError(
                f"{plan_file} was planned on the map {planned_on['map']['path']}, not on a simulated world; "
                "give --world to say which world to replay it in (--world with that map.yaml makes its occupied "
                "cells the obstacles)"
            )
        raise InputError(f"{plan_file} does not record the world it was planned on; give --world")
    world = World.load(given)
    if recorded is not None and content_hash(world.to_dict()) != recorded["sha256"]:
        raise InputError(
            f"--world {given} is not the world {plan_file} was planned on ({recorded['name']}, sha256 "
            f"{recorded['sha256'][:12]}); leave --world out to replay in that one, or plan again"
        )
    return world


def replay_robot(plan_file: str | Path, planned_on: dict[str, Any], given: str | None) -> Robot:
    """The robot to replay a plan with: the one it records, or ``given`` if that is the same robot."""
    recorded = planned_on.get("robot")
    if given is None:
        if recorded is not None:
            return Robot.from_dict(recorded["description"], source=recorded.get("source", ""))
        return Robot.load("jackal")
    robot = Robot.load(given)
    if recorded is not None and content_hash(robot.to_dict()) != recorded["sha256"]:
        raise InputError(
            f"--robot {given} is not the robot {plan_file} was planned for ({recorded['name']}, sha256 "
            f"{recorded['sha256'][:12]}); leave --robot out to replay with that one, or plan again"
        )
    return robot


def git_commit() -> str | None:
    """The commit of the git checkout mplog runs from, with ``-dirty`` if tracked files differ from it; None when
    mplog is not run from a checkout (an installed wheel) or git is missing."""
    import subprocess

    root = Path(__file__).resolve().parent.parent
    try:
        commit = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        changed = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no", "--", "mplog"],
            capture_output=True, text=True, timeout=10, check=True,
        ).stdout.strip()  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return commit + ("-dirty" if changed else "")
