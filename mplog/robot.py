"""The robot description and its kinematics.

One description (a TOML file; ``jackal`` is built in) feeds the simulator, the planners and the
reports. Twist-to-wheel-speed kinematics live here and nowhere else: a skid steer is driven like a
differential drive, left and right wheels of a side sharing one speed.
"""

from __future__ import annotations

import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mplog.errors import ConfigError
from mplog.geometry import FloatArray, se3_from_xyz_rpy
from mplog.resources import resolve_description

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


@dataclass(frozen=True)
class Robot:
    """A wheeled (skid-steer or differential) robot. SI units, REP-103 base_link frame."""

    name: str
    wheel_radius: float
    track_width: float
    wheelbase: float
    mass: float
    wheel_mass: float
    length: float
    width: float
    height: float
    chassis_height: float
    max_linear_speed: float
    max_angular_speed: float
    max_linear_accel: float
    max_angular_accel: float
    max_wheel_speed: float
    max_wheel_torque: float
    lidar_xyz: tuple[float, float, float] = (0.0, 0.0, 0.4)
    lidar_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        for name in (
            "wheel_radius",
            "track_width",
            "wheelbase",
            "mass",
            "length",
            "width",
            "max_linear_speed",
            "max_angular_speed",
            "max_wheel_speed",
            "max_wheel_torque",
        ):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ConfigError(f"robot '{self.name}': {name} must be a positive number, got {value}")

    @classmethod
    def load(cls, name_or_path: str | Path = "jackal") -> Robot:
        """A built-in robot by name, or one described by a TOML file."""
        path = resolve_description(name_or_path, "robots")
        try:
            doc = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"robot file {path}: {exc}") from None
        return cls.from_dict(doc, source=str(path))

    @classmethod
    def from_dict(cls, doc: dict[str, Any], source: str = "") -> Robot:
        """A robot from the sections of a robot TOML (or from ``to_dict``'s output)."""
        try:
            lidar = doc.get("lidar", {})
            return cls(
                name=str(doc["name"]),
                **{k: float(v) for k, v in doc["kinematics"].items()},
                **{k: float(v) for k, v in doc["body"].items()},
                **{k: float(v) for k, v in doc["limits"].items()},
                lidar_xyz=_three(lidar.get("xyz", (0.0, 0.0, 0.4))),
                lidar_rpy=_three(lidar.get("rpy", (0.0, 0.0, 0.0))),
                source=source,
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"robot description {source or '(inline)'} is incomplete or invalid: {exc}") from None

    def to_dict(self) -> dict[str, Any]:
        """The description in the sections of a robot TOML, for libraries and bags to carry."""
        d = asdict(self)
        return {
            "name": d["name"],
            "kinematics": {k: d[k] for k in ("wheel_radius", "track_width", "wheelbase")},
            "body": {k: d[k] for k in ("mass", "wheel_mass", "length", "width", "height", "chassis_height")},
            "limits": {
                k: d[k]
                for k in (
                    "max_linear_speed",
                    "max_angular_speed",
                    "max_linear_accel",
                    "max_angular_accel",
                    "max_wheel_speed",
                    "max_wheel_torque",
                )
            },
            "lidar": {"xyz": list(d["lidar_xyz"]), "rpy": list(d["lidar_rpy"])},
        }

    @property
    def lidar_extrinsic(self) -> FloatArray:
        """base_link -> lidar as a 4 x 4 transform."""
        return se3_from_xyz_rpy(self.lidar_xyz, self.lidar_rpy)

    @property
    def footprint(self) -> FloatArray:
        """The footprint polygon (4, 2) in base_link, counter-clockwise from the front left corner."""
        hl, hw = 0.5 * self.length, 0.5 * self.width
        return np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])

    @property
    def footprint_radius(self) -> float:
        """Radius of the circle around base_link that holds the footprint."""
        return float(np.hypot(0.5 * self.length, 0.5 * self.width))

    def twist_to_wheel_speeds(self, v: ArrayLike, w: ArrayLike, track_scale: float = 1.0) -> FloatArray:
        """Left and right wheel speeds (..., 2) in rad/s for a twist (m/s, rad/s).

        ``track_scale`` multiplies the track width, as skid-steer controllers do to make up for the
        yaw lost to wheel scrub (Jackal's diff_drive_controller uses 1.5).
        """
        v = np.asarray(v, dtype=float)
        w = np.asarray(w, dtype=float)
        half = 0.5 * self.track_width * track_scale
        return np.stack([(v - w * half) / self.wheel_radius, (v + w * half) / self.wheel_radius], axis=-1)

    def wheel_speeds_to_twist(self, left: ArrayLike, right: ArrayLike, track_scale: float = 1.0) -> FloatArray:
        """The twist (..., 2) as v (m/s), w (rad/s) that left and right wheel speeds (rad/s) mean."""
        left = np.asarray(left, dtype=float) * self.wheel_radius
        right = np.asarray(right, dtype=float) * self.wheel_radius
        return np.stack([0.5 * (left + right), (right - left) / (self.track_width * track_scale)], axis=-1)


def _three(values: Any) -> tuple[float, float, float]:
    """Three numbers (x y z or roll pitch yaw); a ValueError for any other count."""
    a, b, c = (float(v) for v in values)
    return a, b, c
