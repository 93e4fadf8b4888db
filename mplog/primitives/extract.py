"""Cutting a log into motion primitives: the paper's Algorithm 1 (MotionPrimitivesGenerator), made exact.

Algorithm 1 samples the command and the pose while the command is not zero and closes an MP when
more than the interval has passed, but as printed it resets its clock at every sample, so it never
says when a window really closes. The rule used here:

- **Motion runs.** The commands are held until the next one arrives (zero-order hold). A run is a
  stretch in which the command in force is not zero (``|v| > zero_v`` or ``|w| > zero_w``) and each
  next command arrives within ``max_command_gap``; after its last command a run lasts one typical
  command period (the median interval), since a robot's controller stops when commands stop.
  Runs are where the robot was commanded to move; commanded stand-still is skipped, as in the paper.
- **Windows.** Each run is cut from its first moving command into back-to-back windows of exactly
  ``duration`` seconds; a window opens where the previous one closed, and a remainder shorter than
  ``duration`` at the end of a run is dropped (so every MP is ``duration`` long, as planning needs).
- **Samples.** A window has K sub-intervals of ``duration / K``. Command k is the time average of
  the held command over sub-interval k (what replaying it for ``dt[k]`` should reproduce); path k is
  the pose at the end of sub-interval k, interpolated from the trajectory and expressed relative to
  the pose at the window's start.
- **Dropped windows** (counted by reason): the window reaches outside the trajectory's time span
  (``no_poses``), or two consecutive poses inside it are more than ``max_pose_gap`` apart
  (``pose_gap``). Times going backwards never reach here: ``Trajectory`` and ``Commands`` refuse them.

Each MP keeps the log it came from (``source``), its start time, its start pose in the map frame and,
given the base's pitch along the trajectory, its mean pitch (the time average over the window).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from mplog.geometry import FloatArray, se2_relative
from mplog.primitives.primitive import MotionPrimitive
from mplog.timeseries import Commands, Trajectory


@dataclass(frozen=True)
class ExtractConfig:
    duration: float = 1.0
    """Seconds per MP (the paper's interval)."""
    samples: int = 5
    """K, samples of command and path per MP (the paper uses 5)."""
    zero_v: float = 1e-3
    """m/s; a linear command at or below this is zero."""
    zero_w: float = 1e-3
    """rad/s; an angular command at or below this is zero."""
    max_command_gap: float = 0.5
    """Seconds; a longer silence between commands ends a run (the robot stops when commands stop)."""
    max_pose_gap: float = 0.35
    """Seconds; a window with a longer gap between consecutive poses is dropped."""


@dataclass
class ExtractStats:
    runs: int = 0
    """Stretches of non-zero commands."""
    moving_seconds: float = 0.0
    windows: int = 0
    dropped: Counter[str] = field(default_factory=Counter)
    """Windows dropped, by reason (``no_poses``, ``pose_gap``)."""
    remainder_seconds: float = 0.0
    """Seconds at the ends of runs too short for a whole window."""


def motion_runs(commands: Commands, config: ExtractConfig) -> list[tuple[float, float]]:
    """``(start, end)`` of every stretch where the robot was commanded to move."""
    if len(commands) == 0:
        return []
    moving = (np.abs(commands.v) > config.zero_v) | (np.abs(commands.w) > config.zero_w)
    # A command holds until the next one if that comes within max_command_gap; otherwise (and after the
    # last command) for one typical command period, after which the robot's controller stops it.
    period = float(np.median(np.diff(commands.t))) if len(commands) > 1 else config.max_command_gap
    gaps = np.append(np.diff(commands.t), np.inf)
    held_until = np.where(
        gaps <= config.max_command_gap, commands.t + gaps, commands.t + min(period, config.max_command_gap)
    )
    n = len(commands)
    runs: list[tuple[float, float]] = []
    start: float | None = None
    for i in range(n):
        if not moving[i]:
            continue
        if start is None:
            start = float(commands.t[i])
        continues = i + 1 < n and moving[i + 1] and held_until[i] >= commands.t[i + 1]
        if not continues:
            runs.append((start, float(held_until[i])))
            start = None
    return runs


def _mean_commands(commands: Commands, edges: FloatArray) -> FloatArray:
    """Time averages (K, 2) of the held command over the intervals between consecutive ``edges`` (K + 1,)."""
    inside = (commands.t > edges[0]) & (commands.t < edges[-1])
    knots = np.unique(np.concatenate([edges, commands.t[inside]]))
    held = commands.at(knots[:-1])  # constant on each piece between knots
    widths = np.diff(knots)
    which = np.searchsorted(edges, knots[:-1], side="right") - 1
    out = np.zeros((len(edges) - 1, 2))
    np.add.at(out, which, held * widths[:, None])
    return out / np.diff(edges)[:, None]


def extract_primitives(
    trajectory: Trajectory,
    commands: Commands,
    config: ExtractConfig | None = None,
    source: str = "",
    pitch: FloatArray | None = None,
) -> tuple[list[MotionPrimitive], ExtractStats]:
    """The MPs of a log, in time order, and what was kept and dropped; ``pitch`` (N,) is the base's pitch
    (rad) at the trajectory's poses, None for level ground."""
    config = config or ExtractConfig()
    stats = ExtractStats()
    prims: list[MotionPrimitive] = []
    if len(trajectory) < 2:
        return prims, stats
    step = config.duration / config.samples
    for run_start, run_end in motion_runs(commands, config):
        stats.runs += 1
        stats.moving_seconds += run_end - run_start
        n_windows = int(np.floor((run_end - run_start) / config.duration + 1e-9))
        stats.remainder_seconds += (run_end - run_start) - n_windows * config.duration
        for j in range(n_windows):
            t0 = run_start + j * config.duration
            stats.windows += 1
            reason = _window_problem(trajectory, t0, t0 + config.duration, config)
            if reason:
                stats.dropped[reason] += 1
                continue
            edges = t0 + step * np.arange(config.samples + 1, dtype=float)
            poses = trajectory.interpolate(edges)
            fine = np.linspace(t0, t0 + config.duration, 4 * config.samples + 1)
            mean_pitch = 0.0 if pitch is None else float(np.mean(np.interp(fine, trajectory.t, pitch)))
            prims.append(
                MotionPrimitive(
                    commands=_mean_commands(commands, edges),
                    dt=np.diff(edges),
                    path=se2_relative(poses[0], poses[1:]),
                    source=source,
                    start_time=float(t0),
                    start_pose=(float(poses[0, 0]), float(poses[0, 1]), float(poses[0, 2])),
                    pitch=mean_pitch,
                )
            )
    return prims, stats


def _window_problem(trajectory: Trajectory, t0: float, t1: float, config: ExtractConfig) -> str:
    """Why the window [t0, t1] cannot be an MP, or "" if it can."""
    if t0 < trajectory.t[0] or t1 > trajectory.t[-1]:
        return "no_poses"
    i0 = int(np.searchsorted(trajectory.t, t0, side="right")) - 1
    i1 = int(np.searchsorted(trajectory.t, t1, side="left"))
    if np.any(np.diff(trajectory.t[i0 : i1 + 1]) > config.max_pose_gap):
        return "pose_gap"
    return ""
