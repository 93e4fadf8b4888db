"""Cutting a log into motion primitives: the paper's Algorithm 1 (MotionPrimitivesGenerator), made exact.

Algorithm 1 samples the command and the pose while the command is not zero and closes an MP when
more than the interval has passed, but as printed it resets its clock at every sample, so it never
says when a window really closes. The rule used here:

- **Motion runs.** The commands are held until the next one arrives (zero-order hold), as the base ran
  them: where it stopped after a timeout the commands carry that stop as a zero
  (``mplog.command_timing``). A run is a stretch in which the command in force is not zero
  (``|v| > zero_v`` or ``|w| > zero_w``); it ends at the next zero command or where the trajectory ends.
  Runs are where the robot was commanded to move; commanded stand-still is skipped, as in the paper.
- **Windows.** Each run is cut from its first moving command into back-to-back windows of exactly
  ``duration`` seconds; a window opens where the previous one closed, and a remainder shorter than
  ``duration`` at the end of a run is dropped (so every MP is ``duration`` long, as planning needs).
- **Samples.** A window has K sub-intervals of ``duration / K``. Command k is the time average of
  the held command over sub-interval k (what replaying it for ``dt[k]`` should reproduce); path k is
  the pose at the end of sub-interval k, interpolated from the trajectory and expressed relative to
  the pose at the window's start.
- **Dropped windows** (counted by reason): the window reaches outside the trajectory's time span
  (``no_poses``), or two consecutive poses inside it are further apart than a real gap
  (``pose_gap``). Poses come at their own rate (wheel odometry at 5 Hz, lidar odometry at the scan
  rate) and are interpolated between; a gap is real when more poses are missing than the stream's
  jitter explains (``pose_gap_limit``). Times going backwards never reach here: ``Trajectory`` and
  ``Commands`` refuse them.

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
    max_pose_gap: float | None = None
    """Seconds; a window with a longer gap between consecutive poses is dropped (None: ``pose_gap_limit``)."""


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
    pose_gap_limit: float = 0.0
    """Seconds between consecutive poses beyond which a window was dropped."""


MIN_POSE_GAP = 0.35
"""Seconds: the shortest gap between poses that counts as real, however fast the poses come."""
GAP_PERIODS = 5.0
"""A gap is real when it spans more than this many of the stream's typical intervals (four poses missing in a
row; one or two lost messages and a 5 Hz stream's jitter are not gaps)."""


def pose_gap_limit(trajectory: Trajectory, config: ExtractConfig) -> float:
    """Seconds between consecutive poses beyond which a window is dropped: ``max_pose_gap`` where given, else
    ``GAP_PERIODS`` typical intervals of the poses, at least ``MIN_POSE_GAP`` and at most the MP's duration (a
    longer gap can hold a whole window without a pose)."""
    if config.max_pose_gap is not None:
        return config.max_pose_gap
    if len(trajectory) < 2:
        return MIN_POSE_GAP
    period = float(np.median(np.diff(trajectory.t)))
    return float(np.clip(GAP_PERIODS * period, MIN_POSE_GAP, config.duration))


def motion_runs(commands: Commands, config: ExtractConfig, end: float | None = None) -> list[tuple[float, float]]:
    """``(start, end)`` of every stretch where the robot was commanded to move: the command in force is not
    zero from its start to the next zero command, or to ``end`` (default: the last command)."""
    if len(commands) == 0:
        return []
    moving = (np.abs(commands.v) > config.zero_v) | (np.abs(commands.w) > config.zero_w)
    last = float(commands.t[-1]) if end is None else max(float(end), float(commands.t[-1]))
    before = np.concatenate([[False], moving[:-1]])
    starts = np.flatnonzero(moving & ~before)
    stops = np.flatnonzero(~moving & before)
    runs = []
    for first, k in zip(starts, np.searchsorted(stops, starts), strict=True):
        stop = float(commands.t[stops[k]]) if k < len(stops) else last
        if stop > commands.t[first]:
            runs.append((float(commands.t[first]), stop))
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
    stats.pose_gap_limit = pose_gap_limit(trajectory, config)
    for run_start, run_end in motion_runs(commands, config, float(trajectory.t[-1])):
        stats.runs += 1
        stats.moving_seconds += run_end - run_start
        n_windows = int(np.floor((run_end - run_start) / config.duration + 1e-9))
        stats.remainder_seconds += (run_end - run_start) - n_windows * config.duration
        for j in range(n_windows):
            t0 = run_start + j * config.duration
            stats.windows += 1
            reason = _window_problem(trajectory, t0, t0 + config.duration, stats.pose_gap_limit)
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


def _window_problem(trajectory: Trajectory, t0: float, t1: float, max_gap: float) -> str:
    """Why the window [t0, t1] cannot be an MP, or "" if it can."""
    if t0 < trajectory.t[0] or t1 > trajectory.t[-1]:
        return "no_poses"
    i0 = int(np.searchsorted(trajectory.t, t0, side="right")) - 1
    i1 = int(np.searchsorted(trajectory.t, t1, side="left"))
    if np.any(np.diff(trajectory.t[i0 : i1 + 1]) > max_gap):
        return "pose_gap"
    return ""
