"""The robot's real top speed and turn rate, learned from a log: what it reached against what it was told.

A description's limits are the maker's; a robot's driver, battery or floor may cap it lower (a Neato's
driver caps the wheels at 0.3 m/s whatever the command). The log shows it: the top forward speed and yaw
rate the trajectory *held for* ``SUSTAIN`` seconds (the motion averaged over ``WINDOW`` seconds first), so
that pose jitter, and the catch-up of odometry delivered late after a dropout, do not pass for speed;
against the largest command. A limit is *capped* where the robot was commanded beyond what it reached (by
``BEYOND``) for at least ``MIN_CAPPED_SECONDS``; then the reached value is the robot's real limit, and
``Robot.with_limits`` makes the description the planner and the simulator use. Where it never was, the
log only says the robot goes at least that fast.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from mplog.geometry import FloatArray
from mplog.robot import Robot
from mplog.timeseries import Commands, Trajectory

WINDOW = 0.6
"""Seconds over which the motion is averaged into a speed (three poses of 5 Hz odometry)."""
STEP = 0.05
"""Seconds between the speed samples."""
SUSTAIN = 1.0
"""Seconds a speed must be held to count as reached."""
BEYOND = 1.1
"""A command beyond this times the speed reached asked for more than the robot gave."""
MIN_CAPPED_SECONDS = 1.0
"""Seconds commanded beyond the speed reached that make it a cap."""


@dataclass(frozen=True)
class AxisLimit:
    """One axis (forward speed, or yaw rate): what the robot reached and what it was commanded."""

    reached: float
    """The top speed reached (m/s or rad/s), either way."""
    forward: float
    """The top speed reached in the positive sense (forward, counter-clockwise)."""
    backward: float
    """The top speed reached in the negative sense (reverse, clockwise), as a positive number."""
    commanded: float | None
    """The largest command (None without commands)."""
    seconds_beyond: float
    """Seconds commanded beyond ``BEYOND`` times the speed reached."""

    @property
    def capped(self) -> bool:
        return self.commanded is not None and self.seconds_beyond >= MIN_CAPPED_SECONDS

    def to_dict(self) -> dict[str, Any]:
        return {
            "reached": round(self.reached, 4),
            "forward": round(self.forward, 4),
            "backward": round(self.backward, 4),
            "commanded": None if self.commanded is None else round(self.commanded, 4),
            "seconds_commanded_beyond": round(self.seconds_beyond, 3),
            "capped": self.capped,
        }


@dataclass(frozen=True)
class LearnedLimits:
    linear: AxisLimit
    angular: AxisLimit

    def robot(self, robot: Robot) -> Robot:
        """``robot`` with the caps the log showed (only where it showed one, and below the description's)."""
        return robot.with_limits(
            self.linear.reached if self.linear.capped else None,
            self.angular.reached if self.angular.capped else None,
            "learned from the log",
        )

    def sentences(self, units: tuple[str, str] = ("m/s", "rad/s")) -> list[str]:
        """Plain words, one sentence (without its full stop) per axis."""
        out = []
        for what, axis, unit, senses in (
            ("speed", self.linear, units[0], ("forward", "reverse")),
            ("turn rate", self.angular, units[1], ("left", "right")),
        ):
            said = (
                f"Top {what} held {axis.reached:.2f} {unit} ({senses[0]} {axis.forward:.2f}, "
                f"{senses[1]} {axis.backward:.2f})"
            )
            if axis.commanded is None:
                out.append(f"{said}; no commands, so no limit can be told from it")
            elif axis.capped:
                out.append(
                    f"{said} while commanded up to {axis.commanded:.2f} {unit} ({axis.seconds_beyond:.1f} s beyond): "
                    f"capped at {axis.reached:.2f} {unit}"
                )
            else:
                out.append(f"{said}, commanded up to {axis.commanded:.2f} {unit}: no cap shown")
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "linear": self.linear.to_dict(),
            "angular": self.angular.to_dict(),
            "window_seconds": WINDOW,
            "held_seconds": SUSTAIN,
        }


def learn_limits(trajectory: Trajectory, commands: Commands | None) -> LearnedLimits | None:
    """What the log shows of the robot's top speed and turn rate (None where the trajectory is too short)."""
    if trajectory.duration < 2 * WINDOW:
        return None
    t = np.arange(trajectory.t[0] + 0.5 * WINDOW, trajectory.t[-1] - 0.5 * WINDOW, STEP)
    measured = _windowed_twist(trajectory, t)
    held = commands.at(t) if commands is not None and len(commands) else None
    axes = []
    for k in range(2):
        forward, backward = (_held(np.maximum(sign * measured[:, k], 0.0)) for sign in (1.0, -1.0))
        reached = max(forward, backward)
        if held is None:
            axes.append(AxisLimit(reached, forward, backward, None, 0.0))
            continue
        c = np.abs(held[:, k])
        beyond = float(np.count_nonzero(c > BEYOND * max(reached, 1e-3)) * STEP)
        axes.append(AxisLimit(reached, forward, backward, float(c.max()), beyond))
    return LearnedLimits(axes[0], axes[1])


def _held(speed: FloatArray) -> float:
    """The highest speed held for SUSTAIN seconds: the largest running minimum over that long."""
    from scipy.ndimage import minimum_filter1d

    return float(np.max(minimum_filter1d(speed, size=max(1, round(SUSTAIN / STEP)), mode="nearest")))


def _windowed_twist(trajectory: Trajectory, t: FloatArray) -> FloatArray:
    """Forward speed and yaw rate (N, 2) over WINDOW around each time ``t``."""
    a = trajectory.interpolate(t - 0.5 * WINDOW)
    b = trajectory.interpolate(t + 0.5 * WINDOW)
    turned = np.angle(np.exp(1j * (b[:, 2] - a[:, 2])))
    heading = a[:, 2] + 0.5 * turned
    forward = (b[:, 0] - a[:, 0]) * np.cos(heading) + (b[:, 1] - a[:, 1]) * np.sin(heading)
    return np.stack([forward, turned], axis=1) / WINDOW
