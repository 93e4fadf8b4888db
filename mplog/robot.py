"""The robot description and its kinematics.

One description feeds the simulator, the planners and the reports. Built in (TOML files under
``data/robots/``, each naming its public source): ``jackal`` and ``husky`` (Clearpath skid steers),
``neato`` (a Neato Botvac), ``turtlebot3_burger`` and ``turtlebot3_waffle`` (differential drives on
casters). Any other robot is a TOML file of the same sections, or a one-line spec of a few numbers
(``Robot.from_spec``). Where no robot is named, the Jackal is assumed, and says so (``assumed``).
Twist-to-wheel-speed kinematics live here and nowhere else: a skid steer is driven like a
differential drive, left and right wheels of a side sharing one speed.
"""

from __future__ import annotations

import sys
from dataclasses import asdict, dataclass, field, replace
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

DRIVES = ("skid-steer", "differential")
"""A skid steer has two wheels a side (front and rear, ``wheelbase`` apart); a differential drive has one wheel a
side on one axle through base_link and rests on frictionless casters."""
DEFAULT_ROBOT = "jackal"
ASSUMED = "no robot was named (--robot): a Clearpath Jackal is assumed"
SPEC_KEYS_NEEDED = ("wheel_radius", "track_width", "max_linear_speed", "length", "width")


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
    drive: str = "skid-steer"
    casters: tuple[tuple[float, float, float], ...] = ()
    """Each caster's x, y (m, base_link) and radius (m); a differential drive rests on them."""
    body_offset: float = 0.0
    """m the body's centre (the footprint's, the chassis') lies ahead of base_link (negative: behind)."""
    source: str = field(default="", compare=False)
    assumed: str = field(default="", compare=False)
    """Why this robot stands in for one nobody named ("" when it was named): said wherever a log's robot matters
    (extract, report, a library's provenance); not part of the description."""

    def __post_init__(self) -> None:
        if self.drive not in DRIVES:
            raise ConfigError(f"robot '{self.name}': drive '{self.drive}' is not one of {', '.join(DRIVES)}")
        if self.drive == "differential" and not self.casters:
            raise ConfigError(f"robot '{self.name}': a differential drive needs at least one [[caster]] to rest on")
        if self.drive == "skid-steer" and (self.casters or not self.wheelbase > 0):
            raise ConfigError(f"robot '{self.name}': a skid steer needs a positive wheelbase and no casters")
        for x, y, radius in self.casters:
            if not (np.isfinite(x) and np.isfinite(y) and 0 < radius <= self.chassis_height + 1e-9):
                raise ConfigError(
                    f"robot '{self.name}': caster at ({x:g}, {y:g}) needs a radius in (0, chassis_height], "
                    f"got {radius:g}"
                )
        for name in (
            "wheel_radius",
            "track_width",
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
    def load(cls, name_or_path: str | Path | None = DEFAULT_ROBOT) -> Robot:
        """A built-in robot by name, one described by a TOML file, or a one-line spec (``from_spec``); None
        (nothing named) is the Jackal, marked as assumed."""
        if name_or_path is None:
            return replace(cls.load(DEFAULT_ROBOT), assumed=ASSUMED)
        if isinstance(name_or_path, str) and ":" in name_or_path and not Path(name_or_path).exists():
            return cls.from_spec(name_or_path)
        path = resolve_description(name_or_path, "robots")
        try:
            doc = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"robot file {path}: {exc}") from None
        return cls.from_dict(doc, source=str(path))

    @classmethod
    def from_spec(cls, spec: str) -> Robot:
        """A generic robot from a few numbers: ``DRIVE:KEY=VALUE,...`` with DRIVE ``differential`` or
        ``skid-steer`` and at least wheel_radius, track_width, max_linear_speed, length and width (m, m/s).

        Any other field of a description may be given (mass, max_angular_speed, wheelbase, ...); the rest
        follow from these: base_link at the axles' height, the body 0.3 m high and 10 kg, a skid steer's
        wheelbase 0.6 of its length, a differential drive's one caster of 0.02 m (at most the axle height)
        0.4 of the length behind, a top yaw rate of 2 v / track, gentle accelerations (2 m/s^2, 5 rad/s^2),
        and the wheel torque the Jackal's sim uses per kg and metre of wheel radius."""
        drive, sep, rest = spec.partition(":")
        drive = drive.strip()
        if not sep or drive not in DRIVES:
            raise ConfigError(f"robot spec '{spec}': start with one of {', '.join(DRIVES)} and a colon")
        given: dict[str, float] = {}
        for item in filter(None, (part.strip() for part in rest.split(","))):
            key, eq, value = item.partition("=")
            try:
                given[key.strip()] = float(value)
            except ValueError:
                raise ConfigError(f"robot spec '{spec}': '{item}' is not KEY=NUMBER") from None
            if not eq:
                raise ConfigError(f"robot spec '{spec}': '{item}' is not KEY=NUMBER")
        missing = [k for k in SPEC_KEYS_NEEDED if k not in given]
        if missing:
            raise ConfigError(
                f"robot spec '{spec}': give at least {', '.join(SPEC_KEYS_NEEDED)} (missing {missing[0]})"
            )
        return cls.from_dict(_spec_document(drive, given), source=f"spec {spec}")

    @classmethod
    def from_dict(cls, doc: dict[str, Any], source: str = "") -> Robot:
        """A robot from the sections of a robot TOML (or from ``to_dict``'s output)."""
        try:
            lidar = doc.get("lidar", {})
            numbers: dict[str, Any] = {
                k: float(v) for section in ("kinematics", "body", "limits") for k, v in doc[section].items()
            }
            return cls(
                name=str(doc["name"]),
                **numbers,
                lidar_xyz=_three(lidar.get("xyz", (0.0, 0.0, 0.4))),
                lidar_rpy=_three(lidar.get("rpy", (0.0, 0.0, 0.0))),
                drive=str(doc.get("drive", "skid-steer")),
                casters=tuple(_three((c["x"], c["y"], c["radius"])) for c in doc.get("caster", [])),
                source=source,
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"robot description {source or '(inline)'} is incomplete or invalid: {exc}") from None

    def to_dict(self) -> dict[str, Any]:
        """The description in the sections of a robot TOML, for libraries and bags to carry. What a skid steer
        centred on base_link leaves at its default (drive, casters, body offset) is left out, so a description
        hashes as it did before those existed."""
        d = asdict(self)
        body = ("mass", "wheel_mass", "length", "width", "height", "chassis_height")
        doc: dict[str, Any] = {
            "name": d["name"],
            "kinematics": {k: d[k] for k in ("wheel_radius", "track_width", "wheelbase")},
            "body": {k: d[k] for k in body} | ({"body_offset": self.body_offset} if self.body_offset else {}),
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
        if self.drive != "skid-steer":
            doc["drive"] = self.drive
        if self.casters:
            doc["caster"] = [{"x": x, "y": y, "radius": r} for x, y, r in self.casters]
        return doc

    def to_toml(self) -> str:
        """The description as a robot TOML file (``Robot.load`` reads it back)."""
        doc = self.to_dict()
        lines = [f"name = {_toml_value(doc['name'])}"]
        if "drive" in doc:
            lines.append(f"drive = {_toml_value(doc['drive'])}")
        for section in ("kinematics", "body", "limits", "lidar"):
            lines += ["", f"[{section}]", *(f"{k} = {_toml_value(v)}" for k, v in doc[section].items())]
        for caster in doc.get("caster", []):
            lines += ["", "[[caster]]", *(f"{k} = {_toml_value(v)}" for k, v in caster.items())]
        return "\n".join(lines) + "\n"

    def with_limits(self, linear: float | None = None, angular: float | None = None, why: str = "") -> Robot:
        """This robot with its top speed (m/s) and yaw rate (rad/s) lowered to ``linear`` and ``angular`` where
        given and lower (a log showed it never goes faster); the wheel speed cap follows the top speed."""
        changes: dict[str, Any] = {}
        if linear is not None and 0 < linear < self.max_linear_speed:
            changes["max_linear_speed"] = float(linear)
            changes["max_wheel_speed"] = min(self.max_wheel_speed, float(linear) / self.wheel_radius)
        if angular is not None and 0 < angular < self.max_angular_speed:
            changes["max_angular_speed"] = float(angular)
        if not changes:
            return self
        return replace(self, **changes, source=f"{self.source} with limits {why}".strip())

    @property
    def lidar_extrinsic(self) -> FloatArray:
        """base_link -> lidar as a 4 x 4 transform."""
        return se3_from_xyz_rpy(self.lidar_xyz, self.lidar_rpy)

    @property
    def footprint(self) -> FloatArray:
        """The footprint polygon (4, 2) in base_link, counter-clockwise from the front left corner."""
        hl, hw, c = 0.5 * self.length, 0.5 * self.width, self.body_offset
        return np.array([[c + hl, hw], [c - hl, hw], [c - hl, -hw], [c + hl, -hw]])

    @property
    def footprint_radius(self) -> float:
        """Radius of the circle around base_link that holds the footprint."""
        return float(np.hypot(abs(self.body_offset) + 0.5 * self.length, 0.5 * self.width))

    @property
    def wheel_hubs(self) -> FloatArray:
        """The driven wheels' hubs (W, 3) in base_link: fl fr rl rr for a skid steer, left right otherwise."""
        z = self.wheel_radius - self.chassis_height
        half_track = 0.5 * self.track_width
        if self.drive == "differential":
            return np.array([[0.0, half_track, z], [0.0, -half_track, z]])
        half_base = 0.5 * self.wheelbase
        return np.array([[sx * half_base, sy * half_track, z] for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1))])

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


def _toml_value(value: Any) -> str:
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(float(value))


def _spec_document(drive: str, given: dict[str, float]) -> dict[str, Any]:
    """The sections of a robot TOML for ``Robot.from_spec``'s numbers, the rest derived from them."""
    r, track, v = given["wheel_radius"], given["track_width"], given["max_linear_speed"]
    length = given["length"]
    mass = given.get("mass", 10.0)
    chassis_height = given.get("chassis_height", r)
    derived = {
        "wheelbase": 0.6 * length if drive == "skid-steer" else 0.0,
        "mass": mass,
        "wheel_mass": 0.03 * mass,
        "height": 0.3,
        "chassis_height": chassis_height,
        "max_angular_speed": 2.0 * v / track,
        "max_linear_accel": 2.0,
        "max_angular_accel": 5.0,
        "max_wheel_speed": v / r,
        "max_wheel_torque": JACKAL_TORQUE_PER_KG_M * mass * r,
    }
    values = derived | given
    sections = {
        "kinematics": ("wheel_radius", "track_width", "wheelbase"),
        "body": ("mass", "wheel_mass", "length", "width", "height", "chassis_height", "body_offset"),
        "limits": (
            "max_linear_speed",
            "max_angular_speed",
            "max_linear_accel",
            "max_angular_accel",
            "max_wheel_speed",
            "max_wheel_torque",
        ),
    }
    known = {k for keys in sections.values() for k in keys}
    unknown = sorted(set(given) - known)
    if unknown:
        raise ConfigError(
            f"robot spec: unknown key '{unknown[0]}'; use fields of a robot description ({', '.join(sorted(known))})"
        )
    doc: dict[str, Any] = {"name": f"generic {drive}", "drive": drive}
    for section, keys in sections.items():
        doc[section] = {k: values[k] for k in keys if k in values}
    doc["lidar"] = {"xyz": [0.0, 0.0, values["height"]], "rpy": [0.0, 0.0, 0.0]}
    if drive == "differential":
        doc["caster"] = [{"x": -0.4 * length, "y": 0.0, "radius": min(0.02, chassis_height)}]
    return doc


JACKAL_TORQUE_PER_KG_M = 5.0 / (17.0 * 0.098)
"""N m of wheel torque per kg of robot and metre of wheel radius: the Jackal's 5 N m (its description) over its
17 kg and 0.098 m wheels, so another robot's sim is as traction-limited at the start as the Jackal's."""
