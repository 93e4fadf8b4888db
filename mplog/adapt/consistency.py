"""Did the robot do what the primitive promised? The paper's two consistency checks, on end poses.

Both compare end poses relative to where the motion started (the frame primitives live in):

- **CCDMP** (consistency check with the designed motion primitive): the observed motion against the
  exemplar of the cluster that was executed, within ``xy`` metres and ``yaw`` radians.
- **CCCMP** (consistency check with a candidate motion primitive): the observed motion against a
  candidate made of the same commands, within ``candidate_xy`` and ``candidate_yaw``.

The defaults come from measurement (``mplog bench consistency``, ``mplog/bench/consistency.py``): with the
library learned from a healthy 200 s synthesized lab teleop log (``mplog synth --duration 200 --seed 0
--azimuth-step 1``, ``mplog extract``, ``mplog cluster --clusters 40``: 186 MPs, 41 clusters), 30 plans
between random free poses in each of ``lab`` and ``open`` were replayed open loop on the healthy DART robot,
739 steps up to each plan's first collision. Their end-pose errors had a median of 0.012 m and 0.014 rad,
a 95th percentile of 0.045 m and 0.116 rad, a 99th of 0.081 m and 0.167 rad and a maximum of 0.119 m and
0.192 rad: a healthy robot does not land exactly where an exemplar did, because the exemplar was recorded
at whatever speed the robot had then (from rest, the first steps' median heading error was 0.040 rad
against 0.013 rad for steps chained after another). The thresholds are the 99th percentiles rounded up:
1.8% of those healthy steps fail CCDMP. CCCMP compares two observations of the same commands, which vary as
much, so it uses the same numbers.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mplog.defaults import DEFAULT_XY, DEFAULT_YAW
from mplog.errors import ConfigError
from mplog.geometry import wrap_angle

PERCENTILE = 99.0
"""The thresholds are this percentile of the healthy robot's end-pose errors (rounded up)."""


@dataclass(frozen=True)
class ConsistencySettings:
    """Thresholds of the two checks (metres, radians)."""

    xy: float = DEFAULT_XY
    """CCDMP: largest end-position error of a motion consistent with its primitive."""
    yaw: float = DEFAULT_YAW
    """CCDMP: largest end-heading error of a motion consistent with its primitive."""
    candidate_xy: float = DEFAULT_XY
    """CCCMP: largest end-position difference of a motion that matches a candidate with the same commands."""
    candidate_yaw: float = DEFAULT_YAW
    """CCCMP: largest end-heading difference of a motion that matches a candidate."""

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f"consistency threshold {name} must be a positive number, got {value!r}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def end_pose_error(expected: ArrayLike, observed: ArrayLike) -> tuple[float, float]:
    """Position (m) and absolute heading (rad) difference of two relative end poses (x, y, yaw)."""
    e = np.asarray(expected, dtype=float).reshape(3)
    o = np.asarray(observed, dtype=float).reshape(3)
    return float(math.hypot(o[0] - e[0], o[1] - e[1])), float(abs(wrap_angle(o[2] - e[2])))


def ccdmp(expected: ArrayLike, observed: ArrayLike, settings: ConsistencySettings) -> bool:
    """Whether an observed motion is consistent with the primitive that was executed."""
    dxy, dyaw = end_pose_error(expected, observed)
    return dxy <= settings.xy and dyaw <= settings.yaw


def cccmp(candidate: ArrayLike, observed: ArrayLike, settings: ConsistencySettings) -> bool:
    """Whether an observed motion matches a candidate made of the same commands."""
    dxy, dyaw = end_pose_error(candidate, observed)
    return dxy <= settings.candidate_xy and dyaw <= settings.candidate_yaw
