"""The plan: a sequence of library primitives from a start to a goal, with the commands that execute it.

Each step says which cluster's primitive to run, where it starts and where it is expected to end, and
its command schedule (v, w held for dt, per sample); running the steps' schedules back to back executes
the plan. The file is versioned JSON (``mplog.plan``); totals are written for readers and recomputed
from the steps on load.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mplog.errors import InputError
from mplog.geometry import FloatArray
from mplog.io.jsonfile import read_document, write_document

PLAN_FORMAT_VERSION = 1


@dataclass(frozen=True)
class PlanStep:
    cluster_id: int
    """The library cluster whose exemplar this step runs."""
    start_pose: FloatArray
    """(3,) map-frame pose where the step starts."""
    end_pose: FloatArray
    """(3,) map-frame pose where the step is expected to end."""
    commands: FloatArray
    """(K, 2) v (m/s) and w (rad/s) per sample."""
    dt: FloatArray
    """(K,) seconds each command is held."""
    path: FloatArray
    """(K, 3) expected map-frame pose after each sample; ``path[-1]`` is ``end_pose``."""
    length: float
    """Path length of the primitive, metres."""

    def __post_init__(self) -> None:
        for name, shape in (("start_pose", (3,)), ("end_pose", (3,))):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float).reshape(shape))
        object.__setattr__(self, "commands", np.asarray(self.commands, dtype=float).reshape(-1, 2))
        object.__setattr__(self, "dt", np.asarray(self.dt, dtype=float).reshape(-1))
        object.__setattr__(self, "path", np.asarray(self.path, dtype=float).reshape(-1, 3))
        if not (self.commands.shape[0] == self.dt.shape[0] == self.path.shape[0] > 0):
            raise InputError("plan step needs as many commands, durations and poses, and at least one")

    @property
    def duration(self) -> float:
        return float(self.dt.sum())

    def to_dict(self) -> dict[str, Any]:
        return {
            "cluster_id": self.cluster_id,
            "start_pose": self.start_pose,
            "end_pose": self.end_pose,
            "length": self.length,
            "duration": self.duration,
            "commands": [[v, w, dt] for (v, w), dt in zip(self.commands, self.dt, strict=True)],
            "path": self.path,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PlanStep:
        schedule = np.asarray(d["commands"], dtype=float).reshape(-1, 3)
        return cls(
            cluster_id=int(d["cluster_id"]),
            start_pose=np.asarray(d["start_pose"], dtype=float),
            end_pose=np.asarray(d["end_pose"], dtype=float),
            commands=schedule[:, :2],
            dt=schedule[:, 2],
            path=np.asarray(d["path"], dtype=float),
            length=float(d["length"]),
        )


@dataclass(frozen=True)
class Plan:
    start: FloatArray
    """(3,) start pose."""
    goal: tuple[float, float, float | None]
    """Goal x, y and yaw (None when any heading will do)."""
    steps: tuple[PlanStep, ...]
    cost: float
    """The search's cost of the plan (its unit follows ``settings['cost']``)."""
    expansions: int
    planning_time: float
    """Seconds the search took."""
    settings: dict[str, Any] = field(default_factory=dict)
    """How the plan was made: planner settings and where the library and map came from; ``planned_on`` holds
    the world or map, robot and library with content hashes (``mplog.provenance``)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", np.asarray(self.start, dtype=float).reshape(3))
        object.__setattr__(self, "steps", tuple(self.steps))

    @property
    def planned_on(self) -> dict[str, Any]:
        """What the plan was made on: ``world`` (or ``map``), ``robot`` and ``library`` records; empty for plans
        written before mplog recorded them."""
        return dict(self.settings.get("planned_on") or {})

    @property
    def length(self) -> float:
        """Total path length, metres."""
        return float(sum(s.length for s in self.steps))

    @property
    def duration(self) -> float:
        """Expected execution time, seconds."""
        return float(sum(s.duration for s in self.steps))

    @property
    def end_pose(self) -> FloatArray:
        return self.steps[-1].end_pose if self.steps else self.start

    def poses(self) -> FloatArray:
        """(N, 3) the start and every expected sample pose of every step, in order."""
        return np.vstack([self.start[None, :], *(s.path for s in self.steps)])

    def times(self) -> FloatArray:
        """(N,) expected time (seconds from the start) of each pose of ``poses``."""
        dts = [s.dt for s in self.steps]
        return np.concatenate([[0.0], np.cumsum(np.concatenate(dts))]) if dts else np.zeros(1)

    def schedule(self) -> FloatArray:
        """(M, 3) the whole command schedule: v (m/s), w (rad/s), dt (s) per sample."""
        if not self.steps:
            return np.zeros((0, 3))
        return np.vstack([np.column_stack([s.commands, s.dt]) for s in self.steps])

    def to_dict(self) -> dict[str, Any]:
        return {
            "start": self.start,
            "goal": list(self.goal),
            "length": self.length,
            "expected_duration": self.duration,
            "cost": self.cost,
            "expansions": self.expansions,
            "planning_time": self.planning_time,
            "settings": self.settings,
            "steps": [s.to_dict() for s in self.steps],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Plan:
        gx, gy, gyaw = d["goal"]
        return cls(
            start=np.asarray(d["start"], dtype=float),
            goal=(float(gx), float(gy), None if gyaw is None else float(gyaw)),
            steps=tuple(PlanStep.from_dict(s) for s in d["steps"]),
            cost=float(d["cost"]),
            expansions=int(d["expansions"]),
            planning_time=float(d["planning_time"]),
            settings=dict(d.get("settings", {})),
        )

    def save(self, path: str | Path) -> Path:
        """Write the plan as ``mplog.plan`` JSON, atomically."""
        return write_document(path, "plan", PLAN_FORMAT_VERSION, self.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> Plan:
        """A plan written by ``save``; a one-line error for a malformed file."""
        doc = read_document(path, "plan", PLAN_FORMAT_VERSION)
        try:
            return cls.from_dict(doc)
        except (KeyError, TypeError, ValueError, InputError) as exc:
            raise InputError(f"{path}: malformed mplog.plan file ({exc})") from None
