"""The edges of the search: a library's enabled primitives, laid out as arrays the planner transforms at once.

Each primitive's path (the origin and its K samples) is resampled into straight pieces no longer than
the costmap's sample spacing, so one matrix product places every collision sample of every primitive
at a search state. Between two of the K samples the path is taken as the straight segment joining them;
at 1 m/s, 1.5 rad/s and 0.2 s samples the true arc bulges from that chord by under 1 cm.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from mplog.errors import InputError
from mplog.geometry import FloatArray
from mplog.primitives.primitive import MotionPrimitive

CostMode = Literal["length", "time"]


@dataclass(frozen=True)
class PrimitiveSet:
    ids: NDArray[np.int64]
    """(P,) cluster id of each primitive."""
    primitives: tuple[MotionPrimitive, ...]
    ends: FloatArray
    """(P, 3) end pose of each primitive relative to its start."""
    points: FloatArray
    """(P, S, 2) collision samples along each path (the start excluded, the end included), relative to the
    start; shorter paths repeat their end point."""
    lengths: FloatArray
    """(P,) path length, metres."""
    durations: FloatArray
    """(P,) seconds."""
    turns: FloatArray
    """(P,) total heading change, |yaw| summed over the samples, radians."""

    @classmethod
    def from_pairs(cls, pairs: Sequence[tuple[int, MotionPrimitive]], sample_spacing: float) -> PrimitiveSet:
        """The set of ``(cluster id, primitive)`` pairs, resampled every ``sample_spacing`` metres or closer."""
        if not pairs:
            raise InputError("the library has no enabled primitives to plan with")
        if not sample_spacing > 0:
            raise InputError(f"sample spacing must be positive, got {sample_spacing}")
        prims = tuple(p for _, p in pairs)
        dense = [_resample(p, sample_spacing) for p in prims]
        width = max(d.shape[0] for d in dense)
        points = np.stack([np.vstack([d, np.repeat(d[-1:], width - d.shape[0], axis=0)]) for d in dense])
        yaw_steps = [np.diff(np.unwrap(np.concatenate([[0.0], p.path[:, 2]]))) for p in prims]
        return cls(
            ids=np.array([i for i, _ in pairs], dtype=np.int64),
            primitives=prims,
            ends=np.array([p.end_pose for p in prims]),
            points=points,
            lengths=np.array([p.path_length() for p in prims]),
            durations=np.array([p.duration for p in prims]),
            turns=np.array([np.abs(s).sum() for s in yaw_steps]),
        )

    def __len__(self) -> int:
        return int(self.ids.shape[0])

    @property
    def reach(self) -> float:
        """Farthest any collision sample gets from the start, metres."""
        return float(np.max(np.hypot(self.points[..., 0], self.points[..., 1])))

    def costs(self, mode: CostMode = "length", turn_penalty: float = 0.0) -> FloatArray:
        """(P,) edge costs: path length (metres) or duration (seconds), plus ``turn_penalty`` per radian turned."""
        if mode == "length":
            base = self.lengths
        elif mode == "time":
            base = self.durations
        else:
            raise InputError(f"unknown cost '{mode}': use 'length' or 'time'")
        if not turn_penalty >= 0:
            raise InputError(f"turn penalty must be zero or positive, got {turn_penalty}")
        return base + turn_penalty * self.turns

    def cost_per_metre(self, costs: FloatArray) -> float:
        """The least cost any primitive pays per metre of straight-line displacement.

        ``h = cost_per_metre * distance`` then never exceeds the cost of getting anywhere, and it is
        consistent: an edge moves the state by at most its chord, and costs at least this much per metre
        of chord. Infinite when no primitive moves (a library of in-place turns reaches nothing).
        """
        chords = np.hypot(self.ends[:, 0], self.ends[:, 1])
        moving = chords > 1e-9
        if not np.any(moving):
            return float("inf")
        return float(np.min(costs[moving] / chords[moving]))


def _resample(primitive: MotionPrimitive, spacing: float) -> FloatArray:
    """(N, 2) points along the polyline origin -> path samples, no two consecutive more than ``spacing`` apart."""
    vertices = np.vstack([np.zeros(2), primitive.path[:, :2]])
    pieces = []
    for a, b in itertools.pairwise(vertices):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / spacing)))
        fractions = np.arange(1, n + 1)[:, None] / n
        pieces.append(a + fractions * (b - a))
    return np.vstack(pieces)
