"""Export a library's enabled exemplars to lattice planners: Nav2 Smac State Lattice and SBPL.

Both planners search a lattice: positions on a grid of ``resolution`` metres and a fixed set of
headings, with the same primitives (rotated) at every start heading. Learned MPs end anywhere, so
each exemplar is rotated to every start heading, its path densified to at most one grid cell (and
half a heading bin) between poses, and its end snapped to the nearest grid point and heading; the
correction is spread along the path in proportion to the distance travelled, so the path stays
smooth and starts exactly at the origin. An exemplar that ends in its start cell snaps to a turn
in place (its positions set to the origin). One that would snap to no motion at all at some start
heading is left out at every heading, so every heading has the same primitives. The largest
correction applied to any pose is reported as the snapping error.

Headings: Nav2's lattice generator spaces them so straight lines land on grid points (0, atan(1/2),
pi/4, ... for 16), and Nav2 reads them from the file; SBPL uses uniform headings 2 pi i / N.

Nav2 file: JSON as written by nav2_smac_planner/lattice_primitives (``version``, ``date_generated``,
``lattice_metadata``, ``primitives`` grouped by ``start_angle_index``), plus ``mplog_cluster_id`` per
primitive, which Nav2 ignores. Learned paths are not arc + line, so a primitive whose heading
changes is written as one arc (``arc_length`` = its length, ``trajectory_radius`` = length / heading
change) and one whose heading does not as a line. Reverse exemplars are written as they move;
Nav2 treats every primitive as forward motion.

SBPL file: ``.mprim`` text (``resolution_m``, ``numberofangles``, ``totalnumberofprimitives``, then per
primitive ``primID`` (0.. within each start angle), ``startangle_c``, ``endpose_c``,
``additionalactioncostmult`` (1: every exemplar takes the same time), ``intermediateposes`` and the
poses, metres from the start cell's centre and radians, first the start pose, last the end pose).
Poses are at most half a cell apart before snapping, so at most about a cell apart after it.
"""

from __future__ import annotations

import datetime as dt
import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mplog.defaults import EXPORT_FORMATS
from mplog.errors import ConfigError, InputError
from mplog.geometry import FloatArray, wrap_angle
from mplog.io.atomic import write_text
from mplog.primitives.library import Library
from mplog.primitives.primitive import MotionPrimitive

NAV2_FILE_VERSION = 1.0


@dataclass(frozen=True)
class LatticePrimitive:
    cluster_id: int
    start_index: int
    end_index: int
    end_cell: tuple[int, int]
    poses: FloatArray
    """(M, 3) from the start pose (included) to the snapped end pose; yaw unwrapped."""
    position_error: float
    heading_error: float

    @property
    def length(self) -> float:
        return float(np.sum(np.hypot(*np.diff(self.poses[:, :2], axis=0).T)))


@dataclass(frozen=True)
class ExportReport:
    path: Path
    format: str
    exemplars: int
    """Exemplars exported (each once per start heading)."""
    primitives: int
    headings: int
    dropped: tuple[int, ...]
    """Cluster ids left out because they snap to no motion."""
    max_position_error: float
    max_heading_error: float


def nav2_headings(count: int) -> FloatArray:
    """Nav2's heading set for ``count`` (a multiple of 8) headings, in [0, 2 pi), ascending.

    The headings point at the cells on the border of a square of half-width count/8 around the
    origin, so a straight primitive along any of them ends on a grid point.
    """
    if count < 8 or count % 8:
        raise ConfigError(f"Nav2 lattices need a multiple of 8 headings, got {count}")
    m = count // 8
    border = [(i, j) for i in range(-m, m + 1) for j in range(-m, m + 1) if max(abs(i), abs(j)) == m]
    return np.sort(np.mod([math.atan2(j, i) for i, j in border], 2.0 * math.pi))


def uniform_headings(count: int) -> FloatArray:
    """``count`` uniform headings 2 pi i / count (SBPL's)."""
    if count < 1:
        raise ConfigError(f"a lattice needs at least one heading, got {count}")
    return 2.0 * math.pi * np.arange(count) / count


def _nearest_heading(headings: FloatArray, yaw: float) -> int:
    return int(np.argmin(np.abs(wrap_angle(headings - yaw))))


def _positive_angle(a: FloatArray) -> FloatArray:
    """Angles in [0, 2 pi), as both planners' files hold them."""
    out = np.mod(a, 2.0 * math.pi)
    out[out >= 2.0 * math.pi] = 0.0  # np.mod of a tiny negative angle rounds to 2 pi
    return out


def _densify(mp: MotionPrimitive, step: float, max_turn: float) -> FloatArray:
    """The MP's poses from the origin, with poses added so no step exceeds ``step`` metres or ``max_turn``."""
    pts = np.vstack([np.zeros(3), mp.path])
    pts[:, 2] = np.unwrap(pts[:, 2])
    out = [pts[:1]]
    for a, b in itertools.pairwise(pts):
        steps = max(1, math.ceil(math.hypot(*(b[:2] - a[:2])) / step), math.ceil(abs(b[2] - a[2]) / max_turn))
        f = np.arange(1, steps + 1)[:, None] / steps
        out.append(a + f * (b - a))
    return np.vstack(out)


def _snap(
    cluster_id: int, local: FloatArray, start_index: int, headings: FloatArray, resolution: float
) -> LatticePrimitive:
    """``local`` (a densified path from the origin) rotated to a start heading and snapped."""
    theta = headings[start_index]
    c, s = math.cos(theta), math.sin(theta)
    poses = np.column_stack([c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1], local[:, 2] + theta])
    end = poses[-1]
    cell = (round(end[0] / resolution), round(end[1] / resolution))
    end_index = _nearest_heading(headings, end[2])
    dyaw = float(wrap_angle(headings[end_index] - end[2]))
    travelled = np.r_[0.0, np.cumsum(np.hypot(*np.diff(poses[:, :2], axis=0).T))]
    if cell == (0, 0):
        # Ends in its start cell: a turn in place.
        shift_xy = -poses[:, :2]
        frac = np.linspace(0.0, 1.0, len(poses))
    else:
        frac = travelled / travelled[-1]
        shift_xy = frac[:, None] * (np.array(cell) * resolution - end[:2])
    snapped = poses.copy()
    snapped[:, :2] += shift_xy
    snapped[:, 2] += frac * dyaw
    return LatticePrimitive(
        cluster_id=cluster_id,
        start_index=start_index,
        end_index=end_index,
        end_cell=cell,
        poses=snapped,
        position_error=float(np.max(np.hypot(shift_xy[:, 0], shift_xy[:, 1]))),
        heading_error=abs(dyaw),
    )


def lattice_primitives(
    exemplars: Sequence[tuple[int, MotionPrimitive]], headings: FloatArray, resolution: float
) -> tuple[list[LatticePrimitive], tuple[int, ...]]:
    """Every exemplar at every start heading, snapped; and the cluster ids left out (no motion)."""
    if not resolution > 0:
        raise ConfigError(f"lattice resolution must be positive, got {resolution}")
    max_turn = 0.5 * float(np.min(np.diff(np.r_[headings, headings[0] + 2.0 * math.pi])))
    by_exemplar = []
    dropped = []
    for cid, mp in exemplars:
        # Half a cell apart before snapping, so poses stay within a cell of each other after it.
        local = _densify(mp, 0.5 * resolution, max_turn)
        snapped = [_snap(cid, local, i, headings, resolution) for i in range(len(headings))]
        if any(p.end_cell == (0, 0) and p.end_index == p.start_index for p in snapped):
            dropped.append(cid)
        else:
            by_exemplar.append(snapped)
    if not by_exemplar:
        raise InputError("no enabled exemplar moves by a lattice cell or heading bin; use a finer --resolution")
    ordered = [prims[i] for i in range(len(headings)) for prims in by_exemplar]
    return ordered, tuple(dropped)


def _report(
    path: Path, fmt: str, prims: list[LatticePrimitive], headings: int, dropped: tuple[int, ...]
) -> ExportReport:
    return ExportReport(
        path=path,
        format=fmt,
        exemplars=len(prims) // headings,
        primitives=len(prims),
        headings=headings,
        dropped=dropped,
        max_position_error=max(p.position_error for p in prims),
        max_heading_error=max(p.heading_error for p in prims),
    )


def nav2_document(prims: list[LatticePrimitive], headings: FloatArray, resolution: float) -> dict[str, Any]:
    """The Nav2 Smac State Lattice primitives file as a JSON-ready dict."""
    entries = []
    radii = []
    for tid, p in enumerate(prims):
        turn = float(wrap_angle(headings[p.end_index] - headings[p.start_index]))
        length = p.length
        rotation = p.end_cell == (0, 0)
        arc = not rotation and p.end_index != p.start_index
        radius = length / abs(turn) if arc else 0.0
        if arc:
            radii.append(radius)
        poses = p.poses if rotation else p.poses[1:]
        entries.append(
            {
                "trajectory_id": tid,
                "start_angle_index": p.start_index,
                "end_angle_index": p.end_index,
                "left_turn": turn >= 0.0,
                "trajectory_radius": round(radius, 5),
                "trajectory_length": 0.0 if rotation else round(length, 5),
                "arc_length": round(length, 5) if arc else 0.0,
                "straight_length": round(length, 5) if not (arc or rotation) else 0.0,
                "poses": [
                    [round(x, 5), round(y, 5), float(yaw)]
                    for x, y, yaw in zip(*poses[:, :2].T, _positive_angle(poses[:, 2]), strict=True)
                ],
                "mplog_cluster_id": p.cluster_id,
            }
        )
    return {
        "version": NAV2_FILE_VERSION,
        "date_generated": dt.date.today().isoformat(),
        "lattice_metadata": {
            "motion_model": "diff",
            "turning_radius": round(max(min(radii, default=resolution), resolution), 5),
            "grid_resolution": resolution,
            "stopping_threshold": 0,
            "num_of_headings": len(headings),
            "heading_angles": [float(h) for h in headings],
            "number_of_trajectories": len(entries),
        },
        "primitives": entries,
    }


def sbpl_text(prims: list[LatticePrimitive], headings: int, resolution: float) -> str:
    """The SBPL ``.mprim`` text."""
    lines = [f"resolution_m: {resolution:.6f}", f"numberofangles: {headings}", f"totalnumberofprimitives: {len(prims)}"]
    per_angle = len(prims) // headings
    for n, p in enumerate(prims):
        lines += [
            f"primID: {n % per_angle}",
            f"startangle_c: {p.start_index}",
            f"endpose_c: {p.end_cell[0]} {p.end_cell[1]} {p.end_index}",
            "additionalactioncostmult: 1",
            f"intermediateposes: {len(p.poses)}",
        ]
        yaws = _positive_angle(p.poses[:, 2])
        lines += [f"{x:.4f} {y:.4f} {yaw:.4f}" for (x, y), yaw in zip(p.poses[:, :2], yaws, strict=True)]
    return "\n".join(lines) + "\n"


def export_library(
    library: Library, path: str | Path, fmt: str, resolution: float = 0.05, headings: int = 16
) -> ExportReport:
    """Write the enabled exemplars of ``library`` as a Nav2 (``nav2``) or SBPL (``sbpl``) lattice file."""
    if fmt not in EXPORT_FORMATS:
        raise ConfigError(f"export format '{fmt}': use one of {', '.join(EXPORT_FORMATS)}")
    path = Path(path)
    angles = nav2_headings(headings) if fmt == "nav2" else uniform_headings(headings)
    exemplars = library.enabled_exemplars()
    if not exemplars:
        raise InputError("the library has no enabled clusters to export")
    prims, dropped = lattice_primitives(exemplars, angles, resolution)
    if fmt == "nav2":
        write_text(path, json.dumps(nav2_document(prims, angles, resolution), indent=1) + "\n")
    else:
        write_text(path, sbpl_text(prims, headings, resolution))
    return _report(path, fmt, prims, headings, dropped)
