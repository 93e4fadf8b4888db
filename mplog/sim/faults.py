"""Locomotion faults: what is physically wrong with the robot the simulator drives.

The robot's own controller does not know about these; the simulated hardware does. A fault set is
given on the command line as repeatable ``--fault NAME=VALUE`` and/or as a TOML file of the same
names, and travels with bags and result files as a plain dict (``to_dict`` / ``from_dict``).
"""

from __future__ import annotations

import math
import sys
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

from mplog.errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

WHEELS = ("fl", "fr", "rl", "rr")
"""Wheel order everywhere in the simulator: front left, front right, rear left, rear right."""

NOMINAL_FRICTION = 0.8
"""Ground-wheel friction of a healthy robot (rubber on a dry indoor floor). In the sim a healthy Jackal's
start is traction-limited below about 0.6 and limited by its rear motors' torque above, where accelerating
has moved the load onto the rear wheels (``mplog bench friction``; docs, "Simulation")."""

_CAPS = ("left_speed_cap", "right_speed_cap")
_NO_CAP = ("none", "off")


@dataclass(frozen=True)
class Faults:
    """Named fault parameters; the defaults are a healthy robot."""

    left_speed_cap: float | None = None
    """Top speed (rad/s) of both left wheels, e.g. a weak motor or a current-limited driver; None = no cap."""
    right_speed_cap: float | None = None
    """Top speed (rad/s) of both right wheels; None = no cap."""
    wheel_radius_scale_fl: float = 1.0
    """Effective rolling radius of the front left wheel over the nominal one (0.9 = a soft tyre)."""
    wheel_radius_scale_fr: float = 1.0
    wheel_radius_scale_rl: float = 1.0
    wheel_radius_scale_rr: float = 1.0
    payload_kg: float = 0.0
    """Extra mass (kg) carried as a point mass at ``payload_offset``."""
    payload_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Where the payload sits: x y z in metres in base_link."""
    torque_scale: float = 1.0
    """Fraction of the nominal wheel torque limit the motors still give (a flat battery is below 1)."""
    friction: float = NOMINAL_FRICTION
    """Ground-wheel Coulomb friction coefficient (a slippery floor is below the nominal)."""

    def __post_init__(self) -> None:
        for name in _CAPS:
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _positive(name, getattr(self, name)))
        for wheel in WHEELS:
            name = f"wheel_radius_scale_{wheel}"
            value = _positive(name, getattr(self, name))
            if not 0.5 <= value <= 1.5:
                raise ConfigError(f"fault {name}: {value:g} is outside 0.5..1.5 (a scale of the nominal wheel radius)")
            object.__setattr__(self, name, value)
        payload = _number("payload_kg", self.payload_kg)
        if payload < 0:
            raise ConfigError(f"fault payload_kg: {payload:g} must not be negative")
        object.__setattr__(self, "payload_kg", payload)
        object.__setattr__(self, "torque_scale", _positive("torque_scale", self.torque_scale))
        object.__setattr__(self, "friction", _positive("friction", self.friction))
        given = self.payload_offset
        parts = given.replace(",", " ").split() if isinstance(given, str) else given
        if not isinstance(parts, (list, tuple)) or len(parts) != 3:
            raise ConfigError(f"fault payload_offset: expected three numbers 'x y z' (m, base_link), got {given!r}")
        object.__setattr__(self, "payload_offset", tuple(_number("payload_offset", v) for v in parts))

    @property
    def wheel_radius_scales(self) -> tuple[float, float, float, float]:
        """Radius scales in wheel order fl, fr, rl, rr."""
        return tuple(getattr(self, f"wheel_radius_scale_{w}") for w in WHEELS)  # type: ignore[return-value]

    @property
    def wheel_speed_caps(self) -> tuple[float | None, float | None, float | None, float | None]:
        """Speed caps (rad/s or None) in wheel order fl, fr, rl, rr."""
        left, right = self.left_speed_cap, self.right_speed_cap
        return (left, right, left, right)

    @property
    def is_nominal(self) -> bool:
        return self == Faults()

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_dict(cls, doc: dict[str, Any], base: Faults | None = None) -> Faults:
        """Faults from a dict of names to values (missing names keep ``base``'s values, default healthy)."""
        unknown = sorted(set(doc) - set(cls.names()))
        if unknown:
            raise ConfigError(f"unknown fault '{unknown[0]}': valid names are {', '.join(cls.names())}")
        values = {k: (None if k in _CAPS and str(v).strip().lower() in _NO_CAP else v) for k, v in doc.items()}
        return replace(base or cls(), **values)

    @classmethod
    def parse(cls, specs: list[str] | tuple[str, ...], base: Faults | None = None) -> Faults:
        """Faults from ``NAME=VALUE`` strings (the CLI's ``--fault``), applied over ``base``.

        Caps take ``none`` to remove them; ``payload_offset`` takes three numbers ("0.1 0 0.05" or "0.1,0,0.05").
        """
        doc: dict[str, Any] = {}
        for spec in specs:
            name, sep, value = spec.partition("=")
            name = name.strip()
            if not sep or not name:
                raise ConfigError(f"fault '{spec}' is not NAME=VALUE; valid names are {', '.join(cls.names())}")
            doc[name] = value.strip()
        return cls.from_dict(doc, base)

    @classmethod
    def load(cls, path: str | Path) -> Faults:
        """Faults from a TOML file of ``name = value`` lines (``payload_offset = [x, y, z]``)."""
        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"faults file {path} does not exist")
        try:
            doc = tomllib.loads(path.read_text())
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ConfigError(f"faults file {path}: {exc}") from None
        try:
            return cls.from_dict(doc)
        except ConfigError as exc:
            raise ConfigError(f"faults file {path}: {exc}") from None

    def to_dict(self) -> dict[str, Any]:
        """Every parameter, caps as None when absent, the offset as a list (JSON-ready)."""
        d = asdict(self)
        d["payload_offset"] = list(self.payload_offset)
        return d

    def describe(self) -> str:
        """One line for people: ``healthy`` or the parameters that differ from a healthy robot."""
        nominal = Faults()
        parts = []
        for name in self.names():
            value = getattr(self, name)
            if value == getattr(nominal, name) or name == "payload_offset":
                continue
            if name == "payload_kg":
                x, y, z = self.payload_offset
                parts.append(f"payload {value:g} kg at ({x:g}, {y:g}, {z:g}) m")
            elif name.endswith("_speed_cap"):
                parts.append(f"{name}={value:g} rad/s")
            else:
                parts.append(f"{name}={value:g}")
        return ", ".join(parts) if parts else "healthy"


def _number(name: str, value: Any) -> float:
    """A finite float from a number or a numeric string (not a bool), or a one-line ConfigError."""
    try:
        if isinstance(value, bool):
            raise ValueError
        number = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"fault {name}: {value!r} is not a number") from None
    if not math.isfinite(number):
        raise ConfigError(f"fault {name}: {value!r} is not a finite number")
    return number


def _positive(name: str, value: Any) -> float:
    number = _number(name, value)
    if number <= 0:
        raise ConfigError(f"fault {name}: {number:g} must be greater than 0")
    return number
