"""The result of one navigation run in the simulator, whichever navigator drove (``mp`` or ``dwa``).

Both navigators (the adaptive MP planner, ``mplog.adapt``, and the normal-navigation baseline,
``mplog.baseline``) write this one format, so their runs under the same world, faults and time limit
compare field for field. What the robot really did is the simulator's ground truth (``trajectory``,
``wheels``); what the navigator believed is ``estimate``; what it sent is ``commands``. The headline
numbers (path length, end point, run time, distance to goal, success) are derived from those and written
into the file for readers, and recomputed on load.

A navigator is a function ``run_<name>(task: NavigationTask, *, log: Path | None = None,
on_progress: Callable[[float], None] | None = None, ...its own options) -> RunResult``: it drives a
``SkidSteerSim`` built from the task, streams the run's MCAP into ``mplog.sim.run_log.RunLog`` when ``log``
is given, reports simulated seconds to ``on_progress``, and builds its result with
``RunResult.from_record``. ``mplog navigate --planner mp|dwa`` (``mplog/cli/navigate.py``) dispatches to
``mplog.adapt.navigate.run_adaptive`` and ``mplog.baseline.run_dwa``.

File: versioned JSON, ``{"format": "mplog.run", "version": 1, ...}``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mplog.defaults import DEFAULT_STOP_TOLERANCE, DEFAULT_XY_TOLERANCE
from mplog.errors import InputError, MplogError
from mplog.geometry import FloatArray
from mplog.io.jsonfile import read_document, write_document
from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.sim.record import SimRecord
from mplog.timeseries import Commands, Trajectory
from mplog.world import World

RUN_FORMAT_VERSION = 1


@dataclass(frozen=True)
class NavigationTask:
    """What a navigator is asked to do, the same for every navigator: the inputs of one run."""

    world: World
    robot: Robot
    goal: tuple[float, float]
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    faults: Faults = field(default_factory=Faults)
    time_limit: float = 20.0
    """Simulated seconds before the run is stopped."""
    xy_tolerance: float = DEFAULT_XY_TOLERANCE
    """Metres from the goal the true end pose must be within for success."""
    stop_tolerance: float = DEFAULT_STOP_TOLERANCE
    """Metres: the navigator stops when its localization says it is this close (the same for every navigator)."""
    seed: int = 0

    def __post_init__(self) -> None:
        try:
            sx, sy, syaw = (float(v) for v in self.start)
            gx, gy = (float(v) for v in self.goal)
        except (TypeError, ValueError):
            raise InputError(f"start must be x y yaw and goal x y, got {self.start!r} and {self.goal!r}") from None
        if not all(math.isfinite(v) for v in (sx, sy, syaw, gx, gy)):
            raise InputError("start and goal must be finite numbers")
        if not (math.isfinite(self.time_limit) and self.time_limit > 0):
            raise InputError(f"time limit must be a positive number of seconds, got {self.time_limit}")
        if not (math.isfinite(self.xy_tolerance) and self.xy_tolerance >= 0):
            raise InputError(f"xy tolerance must be zero or positive, got {self.xy_tolerance}")
        if not (math.isfinite(self.stop_tolerance) and self.stop_tolerance > 0):
            raise InputError(f"stop tolerance must be a positive number of metres, got {self.stop_tolerance}")
        if self.seed < 0:
            raise InputError(f"seed {self.seed} is negative; give a seed of 0 or more")
        self.faults.check_run_length(self.time_limit, "the run's time limit")
        object.__setattr__(self, "start", (sx, sy, syaw))
        object.__setattr__(self, "goal", (gx, gy))

    def truth(self, planner: str, localization: str) -> dict[str, Any]:
        """The ``mplog.truth`` body a run's log carries: what was simulated and asked."""
        return {
            "world": self.world.to_dict(),
            "robot": self.robot.to_dict(),
            "faults": self.faults.to_dict(),
            "faults_summary": self.faults.describe(),
            "seed": self.seed,
            "start": list(self.start),
            "goal": list(self.goal),
            "time_limit": self.time_limit,
            "xy_tolerance": self.xy_tolerance,
            "stop_tolerance": self.stop_tolerance,
            "driver": f"navigate --planner {planner}",
            "localization": localization,
            "frames": {"world": "map", "base": "base_link", "lidar": "velodyne"},
        }


@dataclass(frozen=True)
class WheelSpeeds:
    """Wheel speeds over time: ``t`` (N,) s, ``commanded`` and ``actual`` (N, 4) rad/s, order fl fr rl rr.

    ``commanded`` is what the robot's own controller asked of the motors; ``actual`` what the wheels did
    (a capped or weak wheel falls short of its command).
    """

    t: FloatArray
    commanded: FloatArray
    actual: FloatArray

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float).reshape(-1)
        for name in ("commanded", "actual"):
            value = np.asarray(getattr(self, name), dtype=float).reshape(-1, 4)
            if value.shape[0] != t.shape[0]:
                raise InputError(f"wheel speeds: {t.shape[0]} times but {value.shape[0]} {name} rows")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "t", t)

    @classmethod
    def from_record(cls, record: SimRecord) -> WheelSpeeds:
        return cls(record.t, record.wheel_cmd, record.wheel_actual)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @staticmethod
    def per_side(speeds: FloatArray) -> FloatArray:
        """(N, 2) mean left (fl, rl) and right (fr, rr) wheel speeds of (N, 4) speeds."""
        return np.stack([0.5 * (speeds[:, 0] + speeds[:, 2]), 0.5 * (speeds[:, 1] + speeds[:, 3])], axis=-1)

    def to_dict(self) -> dict[str, Any]:
        return {"t": self.t, "commanded": self.commanded, "actual": self.actual}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> WheelSpeeds:
        return cls(_array(d["t"], 1), _array(d["commanded"], 4), _array(d["actual"], 4))


@dataclass(frozen=True)
class RunResult:
    """One run: where it was asked to go, what was wrong with the robot, and what happened."""

    planner: str
    """Which navigator drove: ``mp`` (adaptive motion primitives) or ``dwa`` (normal navigation)."""
    world: str
    """The world's name (or its file)."""
    robot: str
    start: FloatArray
    """(3,) x, y, yaw where the run started."""
    goal: tuple[float, float]
    trajectory: Trajectory
    """Ground truth: base_link in the world frame on the simulator's clock (starts at 0)."""
    commands: Commands
    """The twist set points the navigator sent, each held until the next."""
    wheels: WheelSpeeds
    faults: Faults = field(default_factory=Faults)
    seed: int = 0
    time_limit: float = math.inf
    """Simulated seconds the navigator was given."""
    xy_tolerance: float = DEFAULT_XY_TOLERANCE
    stop_tolerance: float = DEFAULT_STOP_TOLERANCE
    """Metres: the believed distance to the goal at which the navigator was told to stop."""
    localization: str = "ground-truth"
    """Where the navigator's poses came from: ``ground-truth``, ``ground-truth+noise``, ``kiss-icp``,
    ``wheel-odometry``."""
    estimate: Trajectory | None = None
    """The poses the navigator believed it was at (None when it used the ground truth itself)."""
    collision_samples: int = 0
    """Recorded samples in which the chassis touched an obstacle."""
    end_reason: str = ""
    """Why the run stopped, in a few words: ``goal reached``, ``time limit``, ``no plan``..."""
    wall_time: float = math.nan
    """Wall-clock seconds the run took."""
    details: dict[str, Any] = field(default_factory=dict)
    """Navigator-specific record (settings, plans, votes, events), JSON-ready."""
    inputs: dict[str, Any] = field(default_factory=dict)
    """What the run ran on: ``world`` and ``robot`` (and ``library`` or ``plan``) by name and content hash."""

    def __post_init__(self) -> None:
        start = np.asarray(self.start, dtype=float).reshape(-1)
        if start.shape != (3,):
            raise InputError(f"run start must be x y yaw, got {start.tolist()}")
        gx, gy = (float(v) for v in self.goal)
        if len(self.trajectory) == 0:
            raise InputError("a run result needs at least one pose")
        if not (self.xy_tolerance >= 0):
            raise InputError(f"xy tolerance must be zero or positive, got {self.xy_tolerance}")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "goal", (gx, gy))

    @classmethod
    def from_record(
        cls, task: NavigationTask, planner: str, record: SimRecord, commands: Commands, **kw: Any
    ) -> RunResult:
        """The result of a task from the simulator's record of the whole run (``kw``: the other fields)."""
        from mplog.provenance import robot_record, short, world_record

        inputs = {"world": short(world_record(task.world)), "robot": short(robot_record(task.robot))}
        return cls(
            planner=planner,
            world=task.world.name,
            robot=task.robot.name,
            inputs={**inputs, **kw.pop("inputs", {})},
            start=np.asarray(task.start),
            goal=task.goal,
            trajectory=record.to_trajectory(),
            commands=commands,
            wheels=WheelSpeeds.from_record(record),
            faults=task.faults,
            seed=task.seed,
            time_limit=task.time_limit,
            xy_tolerance=task.xy_tolerance,
            stop_tolerance=task.stop_tolerance,
            collision_samples=int(record.collision.sum()),
            **kw,
        )

    # --- the headline numbers ------------------------------------------------------------------

    @property
    def end_point(self) -> FloatArray:
        """(3,) where the robot really ended: x, y, yaw."""
        return self.trajectory.poses[-1].copy()

    @property
    def path_length(self) -> float:
        """Metres the robot really travelled."""
        return self.trajectory.path_length()

    @property
    def run_time(self) -> float:
        """Simulated seconds from the start to the end of the run."""
        return self.trajectory.duration

    @property
    def distance_to_goal(self) -> float:
        """Metres from where the robot really ended to the goal."""
        x, y, _ = self.end_point
        return float(math.hypot(x - self.goal[0], y - self.goal[1]))

    @property
    def reached(self) -> bool:
        """Whether the robot really ended within ``xy_tolerance`` of the goal (touching obstacles or not)."""
        return self.distance_to_goal <= self.xy_tolerance

    @property
    def success(self) -> bool:
        """Whether the run ended within ``xy_tolerance`` of the goal without ever touching an obstacle."""
        return self.reached and not self.collided

    @property
    def collided(self) -> bool:
        return self.collision_samples > 0

    @property
    def contact_time(self) -> float:
        """Simulated seconds the chassis touched an obstacle: the collided samples times the sample period."""
        t = self.trajectory.t
        return self.collision_samples * float(np.median(np.diff(t))) if len(t) > 1 else 0.0

    def summary(self) -> dict[str, Any]:
        """The headline numbers, JSON-ready."""
        return {
            "success": self.success,
            "reached": self.reached,
            "distance_to_goal": self.distance_to_goal,
            "end_point": self.end_point,
            "path_length": self.path_length,
            "run_time": self.run_time,
            "collided": self.collided,
            "contact_time": self.contact_time,
            "end_reason": self.end_reason,
        }

    def describe(self) -> str:
        """One line for people."""
        x, y, _ = self.end_point
        verdict = "reached" if self.success else "collided on the way to" if self.reached else "missed"
        hit = f", {self.collision_samples} collision samples" if self.collided else ""
        reason = self.end_reason or "ended"
        if reason == "goal reached" and not self.reached:
            reason = "stopped where its own localization put it at the goal"
        return (
            f"{self.planner}: {verdict} ({self.goal[0]:g}, {self.goal[1]:g}) within {self.xy_tolerance:g} m: ended at "
            f"({x:.2f}, {y:.2f}), {self.distance_to_goal:.2f} m from the goal, after {self.run_time:.1f} s and "
            f"{self.path_length:.2f} m ({reason}{hit}); faults: {self.faults.describe()}"
        )

    # --- file ----------------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        est = self.estimate
        return {
            "planner": self.planner,
            "world": self.world,
            "robot": self.robot,
            "start": self.start,
            "goal": list(self.goal),
            "xy_tolerance": self.xy_tolerance,
            "stop_tolerance": self.stop_tolerance,
            "time_limit": self.time_limit if math.isfinite(self.time_limit) else None,
            "faults": self.faults.to_dict(),
            "faults_summary": self.faults.describe(),
            "seed": self.seed,
            "localization": self.localization,
            "summary": self.summary(),
            "collision_samples": self.collision_samples,
            "wall_time": self.wall_time,
            "details": self.details,
            "inputs": self.inputs,
            "trajectory": _trajectory_dict(self.trajectory),
            "estimate": None if est is None else _trajectory_dict(est),
            "commands": {"t": self.commands.t, "v": self.commands.v, "w": self.commands.w},
            "wheels": self.wheels.to_dict(),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any], source: str = "run") -> RunResult:
        try:
            limit = d.get("time_limit")
            est = d.get("estimate")
            commands = d["commands"]
            return cls(
                planner=str(d["planner"]),
                world=str(d["world"]),
                robot=str(d["robot"]),
                start=_array(d["start"], 1),
                goal=tuple(float(v) for v in d["goal"]),  # type: ignore[arg-type]
                trajectory=_trajectory(d["trajectory"]),
                commands=Commands(_array(commands["t"], 1), _array(commands["v"], 1), _array(commands["w"], 1)),
                wheels=WheelSpeeds.from_dict(d["wheels"]),
                faults=Faults.from_dict(d.get("faults") or {}),
                seed=int(d.get("seed", 0)),
                time_limit=math.inf if limit is None else float(limit),
                xy_tolerance=float(d.get("xy_tolerance", DEFAULT_XY_TOLERANCE)),
                stop_tolerance=float(d.get("stop_tolerance", DEFAULT_STOP_TOLERANCE)),
                localization=str(d.get("localization", "ground-truth")),
                estimate=None if est is None else _trajectory(est),
                collision_samples=int(d.get("collision_samples", 0)),
                end_reason=str(d.get("summary", {}).get("end_reason", "")),
                wall_time=math.nan if d.get("wall_time") is None else float(d["wall_time"]),
                details=dict(d.get("details") or {}),
                inputs=dict(d.get("inputs") or {}),
            )
        except MplogError as exc:
            raise InputError(f"{source}: {exc}") from None
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise InputError(f"{source}: malformed mplog.run file ({type(exc).__name__}: {exc})") from None

    def save(self, path: str | Path) -> Path:
        """Write the run as ``mplog.run`` JSON, atomically."""
        return write_document(path, "run", RUN_FORMAT_VERSION, self.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> RunResult:
        """A run written by ``save``; a one-line InputError for anything else."""
        return cls.from_dict(read_document(path, "run", RUN_FORMAT_VERSION), source=str(path))


def _trajectory_dict(trajectory: Trajectory) -> dict[str, Any]:
    return {"t": trajectory.t, "poses": trajectory.poses}


def _trajectory(d: dict[str, Any]) -> Trajectory:
    return Trajectory(_array(d["t"], 1), _array(d["poses"], 3))


def _array(values: Any, width: int) -> FloatArray:
    """A float array of ``width`` columns (1: a plain vector) from JSON lists; null (NaN) is refused."""
    out = np.asarray(values if values is not None else [], dtype=float)
    out = out.reshape(-1) if width == 1 else out.reshape(-1, width)
    if not np.all(np.isfinite(out)):
        raise InputError("run file holds null or non-finite numbers where numbers belong")
    return out
