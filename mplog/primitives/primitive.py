"""The motion primitive (MP): commands sent, paired with the motion they really produced.

An MP holds K samples. Sample k is the command ``commands[k]`` (v in m/s, w in rad/s) held for
``dt[k]`` seconds, after which the robot stood at ``path[k]`` (x, y, yaw) relative to the pose
where the MP started. So ``path[-1]`` is where the MP ends and ``dt.sum()`` how long it takes;
replaying ``commands`` with ``dt`` is how a planner executes it. ``pitch`` says whether it was driven on
a slope, so that a ramp's effect on the motion is not mistaken for the robot's own.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mplog.errors import InputError
from mplog.geometry import FloatArray
from mplog.io.jsonfile import read_document, write_document

PRIMITIVES_FORMAT_VERSION = 1


@dataclass(frozen=True)
class MotionPrimitive:
    commands: FloatArray
    """(K, 2) v (m/s) and w (rad/s), one per sample."""
    dt: FloatArray
    """(K,) seconds each command was held."""
    path: FloatArray
    """(K, 3) x, y, yaw at the end of each sample, relative to the MP's start pose."""
    source: str = ""
    """The log the MP was cut from (a bag path), or how it was made (``kinematics``, ``observed``)."""
    start_time: float = float("nan")
    """When the MP started, in the log's clock (seconds)."""
    start_pose: tuple[float, float, float] | None = None
    """Where the MP started, in the log's map frame."""
    pitch: float = 0.0
    """Mean pitch of base_link over the MP, radians, REP-103 (positive nose down: driving forwards up a ramp is
    negative); 0 on level ground and for files written before MPs carried it."""

    def __post_init__(self) -> None:
        commands = np.asarray(self.commands, dtype=float).reshape(-1, 2)
        dt = np.asarray(self.dt, dtype=float).reshape(-1)
        path = np.asarray(self.path, dtype=float).reshape(-1, 3)
        if not (commands.shape[0] == dt.shape[0] == path.shape[0] > 0):
            raise InputError(
                f"motion primitive needs K commands, K durations and K poses, got "
                f"{commands.shape[0]}, {dt.shape[0]} and {path.shape[0]}"
            )
        if np.any(dt <= 0) or not np.all(np.isfinite(dt)):
            raise InputError("motion primitive sample durations must be positive")
        if not (np.all(np.isfinite(commands)) and np.all(np.isfinite(path)) and np.isfinite(self.pitch)):
            raise InputError("motion primitive holds NaN or infinite values")
        object.__setattr__(self, "commands", commands)
        object.__setattr__(self, "dt", dt)
        object.__setattr__(self, "path", path)

    @property
    def samples(self) -> int:
        return int(self.dt.shape[0])

    @property
    def duration(self) -> float:
        return float(self.dt.sum())

    @property
    def end_pose(self) -> FloatArray:
        return self.path[-1]

    def path_length(self) -> float:
        """Length of the path through the origin and the K samples, in metres."""
        pts = np.vstack([np.zeros(2), self.path[:, :2]])
        return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))

    def to_dict(self) -> dict[str, Any]:
        return {
            "commands": self.commands.tolist(),
            "dt": self.dt.tolist(),
            "path": self.path.tolist(),
            "source": self.source,
            "start_time": self.start_time,
            "start_pose": None if self.start_pose is None else list(self.start_pose),
            "pitch": self.pitch,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> MotionPrimitive:
        try:
            start_time = d.get("start_time")
            start_pose = d.get("start_pose")
            return cls(
                commands=np.asarray(d["commands"], dtype=float),
                dt=np.asarray(d["dt"], dtype=float),
                path=np.asarray(d["path"], dtype=float),
                source=str(d.get("source", "")),
                start_time=float("nan") if start_time is None else float(start_time),
                start_pose=None if start_pose is None else tuple(float(x) for x in start_pose),  # type: ignore[arg-type]
                pitch=float(d.get("pitch", 0.0)),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"malformed motion primitive: {exc}") from None


def save_primitives(
    path: str | Path, primitives: Sequence[MotionPrimitive], metadata: dict[str, Any] | None = None
) -> Path:
    """Write ``primitives.json`` (format ``mplog.primitives``); ``metadata`` records where they came from."""
    body = {"metadata": metadata or {}, "primitives": [p.to_dict() for p in primitives]}
    return write_document(path, "primitives", PRIMITIVES_FORMAT_VERSION, body)


def load_primitives(path: str | Path) -> tuple[list[MotionPrimitive], dict[str, Any]]:
    """The primitives and the metadata of a ``primitives.json``."""
    doc = read_document(path, "primitives", PRIMITIVES_FORMAT_VERSION)
    items = doc.get("primitives")
    if not isinstance(items, list):
        raise InputError(f"{path}: mplog.primitives file has no 'primitives' list")
    try:
        prims = [MotionPrimitive.from_dict(d) for d in items]
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
    return prims, dict(doc.get("metadata", {}))
