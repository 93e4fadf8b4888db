"""Who drives the simulated robot while a log is synthesized: a scripted teleoperator, or a command file.

``ScriptedTeleop`` imitates a person with a joystick, as in the logs the paper learnt from (200 s of
teleop gave 138 one-second motion primitives, so the robot is mostly moving): forward runs at several
speeds, arcs left and right, turns in place, short stops and the odd slow reverse, each held for a
second or a few, with the stick moved smoothly (rate-limited, with a little hand tremor) at 20 Hz.

It keeps the robot away from obstacles the way a careful operator does: before and while holding a
manoeuvre it predicts the path with the nominal unicycle kinematics against the world's clearance map,
and turns away when the path would come closer than the footprint radius plus a margin. The simulated
robot does not move as the prediction says (a skid steer turns less, faults change everything), so the
check runs again at every tick from the pose the simulator reports, and the margin absorbs the rest.

Both drivers answer ``command(t, pose) -> (v, w)`` once per control tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy.ndimage import distance_transform_edt

from mplog.grid import OCCUPIED
from mplog.robot import Robot
from mplog.timeseries import Commands
from mplog.world import World

Pose = tuple[float, float, float]


class Driver(Protocol):
    """Gives the twist set point (m/s, rad/s) to hold from time ``t`` on, seeing the robot at ``pose``."""

    def command(self, t: float, pose: Pose) -> tuple[float, float]: ...


class ScriptedCommands:
    """Replays a command script (zero-order hold), whatever the robot does."""

    def __init__(self, commands: Commands) -> None:
        self.commands = commands

    def command(self, t: float, pose: Pose) -> tuple[float, float]:
        v, w = self.commands.at(np.array([t]))[0]
        return float(v), float(w)


@dataclass(frozen=True)
class Manoeuvre:
    kind: str
    v: float
    w: float
    until: float


# Kinds of manoeuvre, how often an operator picks each, and how long it is held (s).
_KINDS = ("forward", "arc", "turn", "stop", "reverse")
_WEIGHTS = np.array([0.34, 0.38, 0.12, 0.08, 0.08])
_HOLD = {"forward": (1.5, 4.0), "arc": (1.0, 3.0), "turn": (0.8, 2.0), "stop": (0.4, 1.2), "reverse": (0.8, 1.8)}


class ScriptedTeleop:
    """A seeded teleoperator for ``world`` and ``robot``; the same seed and poses give the same commands.

    ``margin`` (m) is the clearance kept beyond the footprint's radius; ``horizon`` (s) how far ahead a
    manoeuvre's path is checked; ``accel`` (m/s^2, rad/s^2) how fast the stick moves.
    """

    def __init__(
        self,
        world: World,
        robot: Robot,
        seed: int | np.random.SeedSequence,
        rate_hz: float = 20.0,
        margin: float = 0.3,
        horizon: float = 2.0,
        accel: tuple[float, float] = (1.5, 3.0),
    ) -> None:
        self.rng = np.random.default_rng(seed)
        self.dt = 1.0 / rate_hz
        self.required = robot.footprint_radius + margin
        self.horizon = horizon
        self.accel = accel
        self.max_v = min(1.2, robot.max_linear_speed)
        self._clearance = _ClearanceMap(world)
        self._current = (0.0, 0.0)
        self._manoeuvre = Manoeuvre("stop", 0.0, 0.0, 0.0)

    def command(self, t: float, pose: Pose) -> tuple[float, float]:
        m = self._manoeuvre
        if self._over(m, t, pose):
            m = self._manoeuvre = self._pick(t, pose)
        tremor = self.rng.normal(0.0, (0.01, 0.02)) if m.kind not in ("stop", "escape") else (0.0, 0.0)
        self._current = self._ramp(self._current, (m.v + tremor[0], m.w + tremor[1]))
        return self._current

    def _over(self, m: Manoeuvre, t: float, pose: Pose) -> bool:
        """Whether to drop the manoeuvre: its time is up or its path is no longer clear; an escape turn ends
        as soon as the way ahead is clear."""
        if m.kind == "escape":
            return self._safe(pose, (self._current[0], 0.0), (0.5, 0.0))
        return t >= m.until or not self._safe(pose, self._current, (m.v, m.w))

    def _pick(self, t: float, pose: Pose) -> Manoeuvre:
        """A random manoeuvre whose path is clear; else turn in place towards open space; else back away."""
        for _ in range(8):
            m = self._draw(t)
            if self._safe(pose, self._current, (m.v, m.w)):
                return m
        turn = self._escape_turn(pose)
        if self._safe(pose, self._current, (0.0, turn)):
            return Manoeuvre("escape", 0.0, turn, math.inf)
        return self._back_away(t, pose)

    def _draw(self, t: float) -> Manoeuvre:
        rng = self.rng
        kind = str(rng.choice(_KINDS, p=_WEIGHTS))
        side = 1.0 if rng.random() < 0.5 else -1.0
        if kind == "forward":
            v, w = rng.uniform(0.25, self.max_v), rng.normal(0.0, 0.05)
        elif kind == "arc":
            v, w = rng.uniform(0.2, 0.9), side * rng.uniform(0.3, 1.2)
        elif kind == "turn":
            v, w = 0.0, side * rng.uniform(0.5, 1.5)
        elif kind == "reverse":
            v, w = -rng.uniform(0.15, 0.4), rng.normal(0.0, 0.2)
        else:
            v, w = 0.0, 0.0
        lo, hi = _HOLD[kind]
        return Manoeuvre(kind, float(v), float(w), t + float(rng.uniform(lo, hi)))

    def _escape_turn(self, pose: Pose) -> float:
        """Turn rate towards the nearest heading with a clear straight path (random side when tied)."""
        x, y, yaw = pose
        first = 1.0 if self.rng.random() < 0.5 else -1.0
        for turn in np.linspace(0.4, math.pi, 8):
            for side in (first, -first):
                if self._safe((x, y, yaw + side * turn), (0.0, 0.0), (0.5, 0.0)):
                    return side * 0.9
        return first * 0.9

    def _back_away(self, t: float, pose: Pose) -> Manoeuvre:
        """Too close to turn: the short motion that gains the most clearance."""
        candidates = [(-0.2, 0.0), (0.2, 0.0), (-0.15, 0.6), (-0.15, -0.6), (0.15, 0.6), (0.15, -0.6)]
        best = max(candidates, key=lambda c: self._min_clearance(pose, self._current, c, 1.0))
        return Manoeuvre("recover", best[0], best[1], t + 0.5)

    def _safe(self, pose: Pose, current: tuple[float, float], target: tuple[float, float]) -> bool:
        return self._min_clearance(pose, current, target, self.horizon) >= self.required

    def _min_clearance(
        self, pose: Pose, current: tuple[float, float], target: tuple[float, float], horizon: float
    ) -> float:
        return float(self._clearance.at(self._rollout(pose, current, target, horizon)).min())

    def _rollout(
        self, pose: Pose, current: tuple[float, float], target: tuple[float, float], horizon: float
    ) -> np.ndarray:
        """Positions (n, 2) the nominal unicycle passes holding ``target`` (ramped from ``current``)."""
        x, y, yaw = pose
        cmd = current
        step = 0.1
        out = [(x, y)]
        for _ in range(round(horizon / step)):
            cmd = self._ramp(cmd, target, step)
            x += cmd[0] * math.cos(yaw) * step
            y += cmd[0] * math.sin(yaw) * step
            yaw += cmd[1] * step
            out.append((x, y))
        return np.array(out)

    def _ramp(
        self, current: tuple[float, float], target: tuple[float, float], dt: float | None = None
    ) -> tuple[float, float]:
        dt = self.dt if dt is None else dt
        dv, dw = self.accel[0] * dt, self.accel[1] * dt
        v = current[0] + min(max(target[0] - current[0], -dv), dv)
        w = current[1] + min(max(target[1] - current[1], -dw), dw)
        return float(v), float(w)


class _ClearanceMap:
    """Distance (m) from any point of the floor to the nearest obstacle; zero off the world's bounds."""

    def __init__(self, world: World, resolution: float = 0.05) -> None:
        self.grid = world.occupancy_grid(resolution)
        self.distance = distance_transform_edt(self.grid.data != OCCUPIED) * resolution

    def at(self, xy: np.ndarray) -> np.ndarray:
        rc = self.grid.cell_of(xy)
        inside = self.grid.contains(xy)
        rows, cols = self.grid.shape
        values = self.distance[np.clip(rc[..., 0], 0, rows - 1), np.clip(rc[..., 1], 0, cols - 1)]
        return np.where(inside, values, 0.0)
