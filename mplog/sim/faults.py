"""Locomotion faults: what is physically wrong with the robot the simulator drives.

The robot's own controller does not know about these; the simulated hardware does. A fault set is
given on the command line as repeatable ``--fault NAME=VALUE`` and/or as a TOML file of the same
names, and travels with bags and result files as a plain dict (``to_dict`` / ``from_dict``).

Degradation starts somewhere (a tyre punctures, a motor overheats), so a fault can also change during a
run: a ``FaultSchedule`` sets one fault to a new value from a start time, optionally ramping in linearly
and ending. ``--fault left_speed_cap=5@12`` is a cap from t = 12 s, ``@12+3`` ramps it in over 3 s,
``@12+3..20`` ends it at 20 s; the TOML file takes ``[[schedule]]`` tables. ``Faults.at(t)`` gives the
values in force at a time, which is what the simulator applies.
"""

from __future__ import annotations

import itertools
import math
import sys
from dataclasses import dataclass, fields, replace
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
"""Ground-wheel friction of a healthy robot (rubber on a dry indoor floor). ``mplog bench friction`` measures
what friction does to a turn on the spot and to a start from rest, healthy and loaded (docs, "Simulation")."""

_CAPS = ("left_speed_cap", "right_speed_cap")
_NO_CAP = ("none", "off")
_SCHEDULE_KEYS = ("name", "value", "start", "ramp", "end")


@dataclass(frozen=True)
class FaultSchedule:
    """One fault taking ``value`` during a run: from ``start`` (seconds on the run's clock) it moves linearly
    from the value in force before to ``value`` over ``ramp`` seconds (0: at once), holds it, and at ``end``
    (None: never) goes back. The value is checked as that fault's values are (``Faults``)."""

    name: str
    value: Any
    start: float
    ramp: float = 0.0
    end: float | None = None

    def __post_init__(self) -> None:
        if self.name not in Faults.names():
            raise ConfigError(f"unknown fault '{self.name}' in a schedule: valid names are {', '.join(Faults.names())}")
        value = self.value
        if self.name in _CAPS and str(value).strip().lower() in _NO_CAP:
            value = None
        object.__setattr__(self, "value", getattr(replace(Faults(), **{self.name: value}), self.name))
        what = f"fault schedule {self.name}"
        start = _number(f"{self.name} start", self.start)
        ramp = _number(f"{self.name} ramp", self.ramp)
        if start < 0:
            raise ConfigError(f"{what}: start {start:g} s is negative (seconds from the start of the run)")
        if ramp < 0:
            raise ConfigError(f"{what}: ramp {ramp:g} s is negative")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "ramp", ramp)
        if self.end is not None:
            end = _number(f"{self.name} end", self.end)
            if end <= start + ramp:
                raise ConfigError(f"{what}: end {end:g} s must come after the start plus the ramp ({start + ramp:g} s)")
            object.__setattr__(self, "end", end)

    def fraction(self, t: float) -> float:
        """How far the fault has come at ``t``: 0 before the start and after the end, 1 once ramped in."""
        if t < self.start or (self.end is not None and t >= self.end):
            return 0.0
        return 1.0 if self.ramp == 0 else min(1.0, (t - self.start) / self.ramp)

    def describe(self) -> str:
        value = _format_value(self.name, self.value)
        ramp = f" (ramp {self.ramp:g} s)" if self.ramp else ""
        end = f" to {self.end:g} s" if self.end is not None else ""
        return f"{self.name}={value} from {self.start:g} s{ramp}{end}"

    def to_dict(self) -> dict[str, Any]:
        value = list(self.value) if self.name == "payload_offset" else self.value
        return {"name": self.name, "value": value, "start": self.start, "ramp": self.ramp, "end": self.end}

    @classmethod
    def from_dict(cls, doc: Any) -> FaultSchedule:
        if not isinstance(doc, dict):
            raise ConfigError(f"a fault schedule must be a table of {', '.join(_SCHEDULE_KEYS)}, got {doc!r}")
        unknown = sorted(set(doc) - set(_SCHEDULE_KEYS))
        missing = [key for key in ("name", "value", "start") if key not in doc]
        if unknown or missing:
            wrong = f"unknown key '{unknown[0]}'" if unknown else f"no '{missing[0]}'"
            raise ConfigError(f"fault schedule {doc.get('name', '?')}: {wrong}; give name, value, start, ramp, end")
        return cls(str(doc["name"]), doc["value"], doc["start"], doc.get("ramp", 0.0), doc.get("end"))

    @classmethod
    def parse(cls, name: str, spec: str) -> FaultSchedule:
        """``VALUE@START[+RAMP][..END]``, the CLI's form (``5@12``, ``5@12+3``, ``5@12+3..20``)."""
        value, _, when = spec.rpartition("@")
        when, until, end = when.partition("..")
        start, plus, ramp = when.partition("+")
        if not value.strip() or not start.strip() or (plus and not ramp.strip()) or (until and not end.strip()):
            raise ConfigError(f"fault '{name}={spec}': give VALUE@START[+RAMP][..END] in seconds, e.g. {name}=5@12+3")
        return cls(
            name,
            value.strip(),
            _number(f"{name} start", start.strip()),
            _number(f"{name} ramp", ramp.strip()) if ramp.strip() else 0.0,
            _number(f"{name} end", end.strip()) if end.strip() else None,
        )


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
    schedule: tuple[FaultSchedule, ...] = ()
    """Faults that change during the run; the values above are those in force outside every schedule."""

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
        schedule = tuple(sorted(self.schedule, key=lambda s: (s.name, s.start)))
        for before, after in itertools.pairwise(schedule):
            if before.name == after.name and (before.end is None or before.end > after.start):
                until = "to the end of the run" if before.end is None else f"to {before.end:g} s"
                raise ConfigError(
                    f"fault schedules of {before.name} overlap: the one from {before.start:g} s runs {until}, past the "
                    f"start of the next at {after.start:g} s; give the first an end at or before {after.start:g} s"
                )
        object.__setattr__(self, "schedule", schedule)

    @property
    def wheel_radius_scales(self) -> tuple[float, float, float, float]:
        """Radius scales in wheel order fl, fr, rl, rr."""
        return tuple(getattr(self, f"wheel_radius_scale_{w}") for w in WHEELS)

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
        """The fault names (the schedule is not one)."""
        return tuple(f.name for f in fields(cls) if f.name != "schedule")

    def at(self, t: float, top_wheel_speed: float) -> Faults:
        """The values in force at ``t`` s, without a schedule. A cap ramping in from none (or out to none) moves
        from (to) ``top_wheel_speed``, the robot's own limit, where no cap is the same as that cap."""
        if not self.schedule:
            return self
        values: dict[str, Any] = {}
        for s in self.schedule:
            fraction = s.fraction(t)
            if fraction == 0.0:
                continue
            before = getattr(self, s.name)
            if fraction == 1.0:
                values[s.name] = s.value
            elif s.name in _CAPS:
                a, b = (top_wheel_speed if x is None else x for x in (before, s.value))
                values[s.name] = a + fraction * (b - a)
            elif s.name == "payload_offset":
                values[s.name] = tuple(a + fraction * (b - a) for a, b in zip(before, s.value, strict=True))
            else:
                values[s.name] = before + fraction * (s.value - before)
        return replace(self, schedule=(), **values)

    def change_times(self, ramp_step: float) -> list[float]:
        """Sorted times (s) at which the values in force change: starts, ends and every ``ramp_step`` of a ramp."""
        times: set[float] = set()
        for s in self.schedule:
            times.add(s.start)
            if s.ramp:
                steps = math.ceil(s.ramp / ramp_step)
                times.update(s.start + s.ramp * k / steps for k in range(1, steps + 1))
            if s.end is not None:
                times.add(s.end)
        return sorted(times)

    def check_run_length(self, seconds: float, what: str = "the run") -> None:
        """Refuse a schedule that starts once a run of ``seconds`` is over (it would never act)."""
        for s in self.schedule:
            if s.start >= seconds:
                raise ConfigError(
                    f"fault schedule {s.name} starts at {s.start:g} s, after {what} ends ({seconds:g} s): give a start "
                    f"below {seconds:g} s"
                )

    @classmethod
    def from_dict(cls, doc: dict[str, Any], base: Faults | None = None) -> Faults:
        """Faults from a dict of names to values and an optional ``schedule`` list of tables (``FaultSchedule``
        fields); missing names keep ``base``'s values (default healthy), a schedule is added to ``base``'s."""
        doc = dict(doc)
        entries = doc.pop("schedule", None) or []
        if not isinstance(entries, list):
            raise ConfigError("schedule: give a list of tables ([[schedule]] in TOML) with name, value, start")
        unknown = sorted(set(doc) - set(cls.names()))
        if unknown:
            raise ConfigError(f"unknown fault '{unknown[0]}': valid names are {', '.join(cls.names())}")
        values: dict[str, Any] = {
            k: (None if k in _CAPS and str(v).strip().lower() in _NO_CAP else v) for k, v in doc.items()
        }
        base = base or cls()
        schedule = base.schedule + tuple(FaultSchedule.from_dict(entry) for entry in entries)
        return replace(base, **values, schedule=schedule)

    @classmethod
    def parse(cls, specs: list[str] | tuple[str, ...], base: Faults | None = None) -> Faults:
        """Faults from ``NAME=VALUE`` and ``NAME=VALUE@START[+RAMP][..END]`` strings (the CLI's ``--fault``),
        applied over ``base``: a value replaces the base's, schedules of a name replace the base's of that name.

        Caps take ``none`` to remove them; ``payload_offset`` takes three numbers ("0.1 0 0.05" or "0.1,0,0.05").
        """
        doc: dict[str, Any] = {}
        schedule: list[FaultSchedule] = []
        for spec in specs:
            name, sep, value = spec.partition("=")
            name = name.strip()
            if not sep or not name:
                raise ConfigError(f"fault '{spec}' is not NAME=VALUE; valid names are {', '.join(cls.names())}")
            if "@" in value:
                schedule.append(FaultSchedule.parse(name, value))
            else:
                doc[name] = value.strip()
        faults = cls.from_dict(doc, base)
        if not schedule:
            return faults
        replaced = {s.name for s in schedule}
        kept = tuple(s for s in faults.schedule if s.name not in replaced)
        return replace(faults, schedule=kept + tuple(schedule))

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
        """Every parameter, caps as None when absent, the offset as a list, and ``schedule`` (a list of
        ``FaultSchedule.to_dict``) where there is one (JSON-ready)."""
        d = {name: getattr(self, name) for name in self.names()}
        d["payload_offset"] = list(self.payload_offset)
        if self.schedule:
            d["schedule"] = [s.to_dict() for s in self.schedule]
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
                parts.append(f"payload {value:g} kg at {_format_value('payload_offset', self.payload_offset)}")
            else:
                parts.append(f"{name}={_format_value(name, value)}")
        parts += [s.describe() for s in self.schedule]
        return ", ".join(parts) if parts else "healthy"


def _format_value(name: str, value: Any) -> str:
    if name == "payload_offset":
        x, y, z = value
        return f"({x:g}, {y:g}, {z:g}) m"
    if name in _CAPS:
        return "none" if value is None else f"{value:g} rad/s"
    return f"{value:g}"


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
