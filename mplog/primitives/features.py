"""Each motion primitive as one feature vector, scaled so that distances mean something physical.

An MP of K samples becomes 6K + 1 numbers: per sample its command (v, w) and the pose it reached
(x, y, and the heading as cos/sin, so headings near +-pi stay close). Each quantity is divided by
its *scale*, the difference that should count as one unit, and the whole vector by sqrt(K). So the
squared distance between two MPs is the mean over samples of the sum of their squared scaled
differences, and a distance of 1 means "on average, one scale unit apart at every sample".

The default scales tie the units together through the paper's 1 s primitive and 1 m of travel:
0.1 m/s held for 1 s moves the robot 0.1 m; 0.1 rad/s turns it 0.1 rad; a heading 0.1 rad off
puts it 0.1 m to the side after the next metre. So 0.1 m/s, 0.1 rad/s, 0.1 m and 0.1 rad weigh
the same. One more number is the MP's mean pitch over its scale (not averaged over samples): an MP
driven up or down a ramp sits apart from the same command on level ground, so a slope's effect forms
clusters of its own instead of blurring the level ones; level MPs (pitch 0) keep their distances. Change
the scales with ``FeatureScales.with_overrides(["xy=0.05"])`` (``--scale xy=0.05``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np

from mplog.errors import ConfigError, InputError
from mplog.geometry import FloatArray
from mplog.primitives.primitive import MotionPrimitive


@dataclass(frozen=True)
class FeatureScales:
    """The difference in each quantity that counts as one unit of feature distance."""

    v: float = 0.1
    """Linear speed command, m/s."""
    w: float = 0.1
    """Angular speed command, rad/s."""
    xy: float = 0.1
    """Position reached (x and y), m."""
    yaw: float = 0.1
    """Heading reached, rad (on the cos/sin chord, which equals the angle for small angles)."""
    pitch: float = 0.05
    """Mean pitch over the MP, rad (about 3 degrees: a 10-degree ramp is 3.5 units from level ground)."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f"feature scale {f.name} must be a positive number, got {value!r}")

    def with_overrides(self, assignments: Sequence[str]) -> FeatureScales:
        """These scales with ``NAME=VALUE`` assignments (names v, w, xy, yaw, pitch) applied."""
        changes: dict[str, float] = {}
        names = [f.name for f in fields(self)]
        for item in assignments:
            name, sep, value = item.partition("=")
            if not sep or name.strip() not in names:
                raise ConfigError(f"feature scale '{item}': use NAME=VALUE with NAME one of {', '.join(names)}")
            try:
                changes[name.strip()] = float(value)
            except ValueError:
                raise ConfigError(f"feature scale '{item}': '{value}' is not a number") from None
        return replace(self, **changes)

    def to_dict(self) -> dict[str, float]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> FeatureScales:
        try:
            return cls(**{k: float(v) for k, v in d.items()})
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"invalid feature scales {d!r}: {exc}") from None


def common_samples(primitives: Sequence[MotionPrimitive]) -> int:
    """The number of samples K all the MPs share; an InputError if they differ or there are none."""
    if not primitives:
        raise InputError("no motion primitives to work with")
    counts = sorted({mp.samples for mp in primitives})
    if len(counts) > 1:
        raise InputError(
            f"motion primitives have different numbers of samples ({', '.join(map(str, counts))}); "
            "cluster MPs extracted with the same settings"
        )
    return counts[0]


def feature_matrix(primitives: Sequence[MotionPrimitive], scales: FeatureScales) -> FloatArray:
    """The (N, 6K + 1) scaled feature vectors of N MPs of K samples each."""
    k = common_samples(primitives)
    commands = np.stack([mp.commands for mp in primitives])
    paths = np.stack([mp.path for mp in primitives])
    parts = np.stack(
        [
            commands[..., 0] / scales.v,
            commands[..., 1] / scales.w,
            paths[..., 0] / scales.xy,
            paths[..., 1] / scales.xy,
            np.cos(paths[..., 2]) / scales.yaw,
            np.sin(paths[..., 2]) / scales.yaw,
        ],
        axis=-1,
    )
    pitch = np.array([[mp.pitch / scales.pitch] for mp in primitives])
    return np.hstack([parts.reshape(len(primitives), 6 * k) / math.sqrt(k), pitch])
