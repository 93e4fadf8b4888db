"""The two time series everything else is built from: where the robot was, and what it was told.

Time is float64 seconds on one clock (the bag's); poses are x, y, yaw in the map frame; commands
are linear (m/s) and angular (rad/s) velocity set points, held until the next one arrives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from mplog.errors import InputError
from mplog.geometry import FloatArray, wrap_angle


def _check_times(t: FloatArray, what: str) -> None:
    if t.ndim != 1:
        raise InputError(f"{what}: times must be one-dimensional")
    if not np.all(np.isfinite(t)):
        raise InputError(f"{what}: times contain NaN or infinite values")
    if t.size > 1 and np.any(np.diff(t) < 0):
        i = int(np.argmax(np.diff(t) < 0))
        raise InputError(f"{what}: time goes backwards at sample {i + 1} ({t[i]:.6f} s then {t[i + 1]:.6f} s)")


@dataclass(frozen=True)
class Trajectory:
    """Planar poses over time: ``t`` (N,) seconds and ``poses`` (N, 3) x, y, yaw."""

    t: FloatArray
    poses: FloatArray

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        poses = np.asarray(self.poses, dtype=float).reshape(-1, 3)
        _check_times(t, "trajectory")
        if poses.shape[0] != t.shape[0]:
            raise InputError(f"trajectory: {t.shape[0]} times but {poses.shape[0]} poses")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "poses", poses)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self) else 0.0

    def path_length(self) -> float:
        """Distance travelled in the plane, in metres."""
        return float(np.sum(np.hypot(*np.diff(self.poses[:, :2], axis=0).T))) if len(self) > 1 else 0.0

    def interpolate(self, t: ArrayLike) -> FloatArray:
        """Poses at times ``t`` (linear in x, y and in unwrapped yaw), clamped to the time span."""
        t = np.asarray(t, dtype=float)
        yaw = np.unwrap(self.poses[:, 2])
        out = np.stack(
            [
                np.interp(t, self.t, self.poses[:, 0]),
                np.interp(t, self.t, self.poses[:, 1]),
                np.interp(t, self.t, yaw),
            ],
            axis=-1,
        )
        out[..., 2] = wrap_angle(out[..., 2])
        return out

    def slice(self, t0: float, t1: float) -> Trajectory:
        """The samples with ``t0 <= t <= t1``."""
        keep = (self.t >= t0) & (self.t <= t1)
        return Trajectory(self.t[keep], self.poses[keep])


@dataclass(frozen=True)
class Commands:
    """Velocity commands: ``t`` (M,) seconds, ``v`` (M,) m/s, ``w`` (M,) rad/s, each held until the next."""

    t: FloatArray
    v: FloatArray
    w: FloatArray

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        v = np.asarray(self.v, dtype=float)
        w = np.asarray(self.w, dtype=float)
        _check_times(t, "commands")
        if not (t.shape == v.shape == w.shape):
            raise InputError(f"commands: {t.shape[0]} times, {v.shape[0]} v and {w.shape[0]} w values")
        if not (np.all(np.isfinite(v)) and np.all(np.isfinite(w))):
            raise InputError("commands: velocities contain NaN or infinite values")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "v", v)
        object.__setattr__(self, "w", w)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def at(self, t: ArrayLike) -> FloatArray:
        """The commands in force at times ``t`` (zero-order hold; zero before the first), as (..., 2)."""
        t = np.asarray(t, dtype=float)
        i = np.searchsorted(self.t, t, side="right") - 1
        held = np.stack([self.v[np.clip(i, 0, None)], self.w[np.clip(i, 0, None)]], axis=-1)
        held[i < 0] = 0.0
        return held

    def with_timeout(self, timeout: float, end: float | None = None) -> tuple[Commands, int]:
        """The commands as a robot's base controller executes them: a non-zero command not followed by
        another within ``timeout`` seconds (a sender that stopped, a gap in an irregular stream) stops the
        robot ``timeout`` after it was sent, as ros_control's ``cmd_vel_timeout`` does. After the last
        command the stop is added only if the log (``end``) runs that long. Also how many stops were added."""
        if len(self) == 0:
            return self, 0
        nxt = np.append(self.t[1:], np.inf if end is None else end)
        moving = (self.v != 0.0) | (self.w != 0.0)
        late = moving & (nxt - self.t > timeout)
        if not np.any(late):
            return self, 0
        t = np.concatenate([self.t, self.t[late] + timeout])
        order = np.argsort(t, kind="stable")
        zeros = np.zeros(int(late.sum()))
        v = np.concatenate([self.v, zeros])[order]
        w = np.concatenate([self.w, zeros])[order]
        return Commands(t[order], v, w), int(late.sum())


@dataclass(frozen=True)
class WheelSpeeds:
    """Per-side wheel speeds over time (rad/s), e.g. the mean of each side's joint states."""

    t: FloatArray
    left: FloatArray
    right: FloatArray

    def at(self, t: ArrayLike) -> FloatArray:
        """Left and right speeds (..., 2) at times ``t``, linearly interpolated (zero outside the span)."""
        t = np.asarray(t, dtype=float)
        return np.stack(
            [
                np.interp(t, self.t, self.left, left=0.0, right=0.0),
                np.interp(t, self.t, self.right, left=0.0, right=0.0),
            ],
            axis=-1,
        )
