"""How the robot's base took its velocity commands: held until the next one, or stopped after a timeout.

Bases differ. ros_control's diff_drive_controller stops the wheels when no command came for its
``cmd_vel_timeout`` (0.5 s by default), as twist_mux's input timeouts do; a Neato's driver, and many
keyboard-teleop setups that send one message per key press, keep the last command until the next.
Reading a log the wrong way loses its motion (a held command read as a stop) or invents some.

The log says which: after a moving command followed by a silence longer than the timeout, the robot
either kept moving as it had since the command (it held it) or came to rest (it timed out). Each such
silence is one piece of evidence; the majority decides. Without evidence the timeout is assumed, which
changes nothing where the commands never fall silent.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from mplog.text import counted
from mplog.timeseries import Commands, Trajectory

COMMAND_TIMEOUT = 0.5
"""Seconds: ros_control's diff_drive_controller stops the wheels when no command came for this long
(its ``cmd_vel_timeout`` default), as twist_mux's usual input timeouts do."""
SETTLE = 0.3
"""Seconds a base takes to come to rest once it has timed out; the motion is judged after it."""
MIN_JUDGED = 0.3
"""Seconds of silence after the timeout and the settling that a silence needs to count as evidence."""
HELD_SHARE = 0.5
"""A robot that still moves at this share of its motion since the command (or more) held the command."""
MIN_RESPONSE = 0.1
"""Below this share of the command the robot is taken not to have moved at all (no evidence either way)."""
EVIDENCE_KEPT = 50
"""Silences listed in the summary (all are counted)."""

Timing = Literal["held", "timeout"]


@dataclass(frozen=True)
class Silence:
    """One moving command followed by a silence longer than the timeout, and what the robot did."""

    time: float
    v: float
    w: float
    seconds: float
    """From the command to the next one (or to the end of the trajectory)."""
    before: float
    """The robot's motion in the first ``timeout`` seconds after the command, as a share of the command."""
    after: float
    """Its motion from ``timeout + SETTLE`` after the command to the next one, as a share of the command."""

    @property
    def verdict(self) -> str:
        """``held``, ``stopped``, or ``no response`` (the robot did not move for this command)."""
        if max(self.before, self.after) < MIN_RESPONSE:
            return "no response"
        return "held" if self.after >= HELD_SHARE * self.before else "stopped"

    def to_dict(self) -> dict[str, Any]:
        return {
            "time": self.time,
            "v": self.v,
            "w": self.w,
            "seconds": round(self.seconds, 6),
            "motion_before": round(self.before, 4),
            "motion_after": round(self.after, 4),
            "verdict": self.verdict,
        }


@dataclass(frozen=True)
class CommandTiming:
    """The decision for one log, the evidence behind it, and the commands as the base ran them."""

    timing: Timing
    timeout: float
    silences: tuple[Silence, ...]
    reason: str
    executed: Commands
    """The commands with a zero added where the base timed out (as they are where it held them)."""
    stops_added: int

    def count(self, verdict: str) -> int:
        return sum(s.verdict == verdict for s in self.silences)

    def note(self, topic: str) -> str:
        """One line for the user: what was decided and why."""
        if self.timing == "held":
            return f"{topic}: the base holds its last command until the next one: {self.reason}"
        added = ""
        if self.stops_added:
            added = f"; {counted(self.stops_added, 'stop')} added where the commands fell silent"
        return (
            f"{topic}: the base is taken to stop {self.timeout:g} s after its last command, as a base controller's "
            f"timeout does: {self.reason}{added}"
        )

    def to_dict(self) -> dict[str, Any]:
        """``summary.json``'s record of the decision and its evidence."""
        return {
            "timing": self.timing,
            "timeout": self.timeout,
            "because": self.reason,
            "silences": len(self.silences),
            "held": self.count("held"),
            "stopped": self.count("stopped"),
            "no_response": self.count("no response"),
            "evidence": [s.to_dict() for s in self.silences[:EVIDENCE_KEPT]],
            "stops_added": self.stops_added,
        }


def decide_command_timing(
    commands: Commands, trajectory: Trajectory, timeout: float = COMMAND_TIMEOUT, forced: Timing | None = None
) -> CommandTiming:
    """Whether the base held or timed out its commands, judged from the motion after each silence
    (``forced`` skips the judgement), and the commands as it ran them."""
    silences = tuple(find_silences(commands, trajectory, timeout))
    held, stopped = (sum(s.verdict == v for s in silences) for v in ("held", "stopped"))
    timing: Timing
    if forced is not None:
        timing, reason = forced, "as asked"
    elif held > stopped:
        timing = "held"
        reason = f"after {held} of {held + stopped} silences longer than {timeout:g} s the robot kept moving"
    elif stopped:
        timing = "timeout"
        reason = f"after {stopped} of {held + stopped} silences longer than {timeout:g} s the robot came to rest"
    else:
        timing = "timeout"
        reason = (
            f"assumed: no silence after a moving command lasted long enough ({timeout + SETTLE + MIN_JUDGED:g} s) "
            "with the robot moving to tell"
        )
    if timing == "held":
        return CommandTiming(timing, timeout, silences, reason, commands, 0)
    end = float(trajectory.t[-1]) if len(trajectory) else None
    executed, added = commands.with_timeout(timeout, end)
    return CommandTiming(timing, timeout, silences, reason, executed, added)


def find_silences(commands: Commands, trajectory: Trajectory, timeout: float) -> list[Silence]:
    """Every moving command followed by a silence long enough to judge, with the motion before and after."""
    if len(commands) == 0 or len(trajectory) < 2:
        return []
    nxt = np.append(commands.t[1:], trajectory.t[-1])
    moving = (commands.v != 0.0) | (commands.w != 0.0)
    judged_from = commands.t + timeout + SETTLE
    candidates = np.flatnonzero(moving & (nxt - judged_from >= MIN_JUDGED))
    scale = _command_scale(commands)
    out = []
    for i in candidates:
        t0, t1 = float(commands.t[i]), float(nxt[i])
        if t0 < trajectory.t[0] or t1 > trajectory.t[-1]:
            continue
        command = np.array([commands.v[i], commands.w[i]])
        before = _share(trajectory, t0, t0 + timeout, command, scale)
        after = _share(trajectory, float(judged_from[i]), t1, command, scale)
        out.append(Silence(t0, float(command[0]), float(command[1]), t1 - t0, before, after))
    return out


def _command_scale(commands: Commands) -> np.ndarray:
    """Typical sizes of v and w in this log, so that a turn and a drive weigh alike."""
    scale = np.array([np.max(np.abs(commands.v)), np.max(np.abs(commands.w))])
    return np.where(scale > 0, scale, 1.0)


def _share(trajectory: Trajectory, t0: float, t1: float, command: np.ndarray, scale: np.ndarray) -> float:
    """The robot's mean twist over [t0, t1] projected on the command, as a share of it (1: as commanded,
    0: at rest, negative: the other way); a capped robot reaches less than 1."""
    inside = trajectory.t[(trajectory.t > t0) & (trajectory.t < t1)]
    poses = trajectory.interpolate(np.concatenate([[t0], inside, [t1]]))
    yaw = np.unwrap(poses[:, 2])
    step = np.diff(poses[:, :2], axis=0)
    heading = 0.5 * (yaw[1:] + yaw[:-1])
    forward = float(np.sum(step[:, 0] * np.cos(heading) + step[:, 1] * np.sin(heading)))
    measured = np.array([forward, yaw[-1] - yaw[0]]) / (t1 - t0) / scale
    c = command / scale
    return float(measured @ c / (c @ c))
