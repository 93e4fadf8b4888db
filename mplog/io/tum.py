"""Trajectories in the TUM RGB-D text format: one line ``t x y z qx qy qz qw`` per pose.

It is what ``evo_traj tum`` and ``evo_ape tum`` read. Lines starting with ``#`` are comments.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from mplog.errors import InputError
from mplog.geometry import FloatArray, se3_from_translation_quaternion, se3_to_translation_quaternion
from mplog.io.atomic import write_text


def format_tum(t: FloatArray, transforms: FloatArray, comment: str = "") -> str:
    """TUM text for times (N,) and 4 x 4 poses (N, 4, 4)."""
    xyz, quat = se3_to_translation_quaternion(np.asarray(transforms, dtype=float).reshape(-1, 4, 4))
    out = io.StringIO()
    for line in comment.splitlines():
        out.write(f"# {line}\n")
    for ti, p, q in zip(np.asarray(t, dtype=float), xyz, quat, strict=True):
        out.write(f"{ti:.9f} {p[0]:.6f} {p[1]:.6f} {p[2]:.6f} {q[0]:.9f} {q[1]:.9f} {q[2]:.9f} {q[3]:.9f}\n")
    return out.getvalue()


def write_tum(path: str | Path, t: FloatArray, transforms: FloatArray, comment: str = "") -> Path:
    """Write a TUM trajectory atomically."""
    return write_text(path, format_tum(t, transforms, comment))


def read_tum(path: str | Path) -> tuple[FloatArray, FloatArray]:
    """Times (N,) and 4 x 4 poses (N, 4, 4) of a TUM trajectory file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such trajectory file")
    rows = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        try:
            values = [float(v) for v in text.replace(",", " ").split()]
        except ValueError:
            raise InputError(f"{path}:{number}: not a TUM line (t x y z qx qy qz qw)") from None
        if len(values) != 8 or not np.all(np.isfinite(values)):
            raise InputError(f"{path}:{number}: a TUM line needs 8 finite numbers (t x y z qx qy qz qw)")
        rows.append(values)
    if not rows:
        raise InputError(f"{path}: the trajectory file holds no poses")
    a = np.array(rows)
    if np.any(np.linalg.norm(a[:, 4:8], axis=1) < 1e-6):
        raise InputError(f"{path}: a pose has an all-zero quaternion")
    transforms = np.stack([se3_from_translation_quaternion(r[1:4], r[4:8]) for r in a])
    return a[:, 0], transforms
