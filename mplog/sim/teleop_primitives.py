"""Teleop-like motion primitives from a kinematic model, without DART: a seeded stand-in for MPs extracted from logs.

A seeded operator drives in segments of 1 to 4 s: straight ahead, arcs, turns in place, short
reverses and stops, with first-order ramps between set points and joystick jitter. The robot
answers like a skid steer: it follows the commands with a lag, turns only ``yaw_efficiency`` of the
commanded yaw rate (wheel scrub; ``mplog bench friction`` measures the simulated Jackal's) with noise on both
speeds, and its poses carry localisation noise. The log is cut into back-to-back windows of K samples and
windows where the robot was told to stand still are dropped, as extraction does.

It is cheap enough to give the hundreds of thousands of MPs ``mplog bench cluster`` clusters and the learned
libraries of ``mplog bench plan``, which synthesized logs (``mplog.sim.synth``) could not give in a benchmark's
time; the tests use it for the same reason. Real numbers come from extracted (or synthesized) logs.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from mplog.primitives.kinematic import DEFAULT_SAMPLE_DT, DEFAULT_SAMPLES, integrate_twists
from mplog.primitives.primitive import MotionPrimitive

# Operator behaviours: (weight, v range m/s, |w| range rad/s, w sign random, w jitter rad/s).
_BEHAVIOURS = (
    (0.38, (0.3, 1.0), (0.0, 0.0), False, 0.08),  # straight ahead
    (0.30, (0.2, 0.8), (0.3, 1.2), True, 0.0),  # arcs
    (0.12, (0.0, 0.0), (0.8, 1.5), True, 0.0),  # turns in place
    (0.08, (-0.3, -0.1), (0.0, 0.0), False, 0.2),  # reverse
    (0.12, (0.0, 0.0), (0.0, 0.0), False, 0.0),  # stops
)


def _set_points(rng: np.random.Generator, n_samples: int, sample_dt: float) -> np.ndarray:
    """(n_samples, 2) piecewise-constant operator set points, segments of 1 to 4 s."""
    out = np.empty((n_samples, 2))
    weights = np.array([b[0] for b in _BEHAVIOURS])
    i = 0
    while i < n_samples:
        length = int(rng.integers(round(1.0 / sample_dt), round(4.0 / sample_dt) + 1))
        _, (v0, v1), (w0, w1), signed, jitter = _BEHAVIOURS[rng.choice(len(_BEHAVIOURS), p=weights / weights.sum())]
        v = rng.uniform(v0, v1)
        w = rng.uniform(w0, w1) * (rng.choice([-1.0, 1.0]) if signed else 1.0) + rng.normal(0.0, jitter)
        out[i : i + length] = (v, w)
        i += length
    return out


def synthetic_teleop_primitives(
    duration: float = 200.0,
    seed: int = 0,
    samples: int = DEFAULT_SAMPLES,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    yaw_efficiency: float = 0.76,
) -> list[MotionPrimitive]:
    """The MPs of ``duration`` seconds of generated teleoperation (about 0.85 per second of log)."""
    rng = np.random.default_rng(seed)
    n_windows = int(duration / (samples * sample_dt))
    n = n_windows * samples
    # Commands: ramps towards the set points (time constant about 0.3 s) plus joystick jitter.
    ramp = 1.0 - np.exp(-sample_dt / 0.3)
    commands = lfilter([ramp], [1.0, ramp - 1.0], _set_points(rng, n, sample_dt), axis=0)
    moving = np.abs(commands) > 0.02
    commands += moving * rng.normal(0.0, [0.02, 0.03], size=(n, 2))
    # Motion: lag (time constant about 0.15 s), scrub on the yaw rate, slip noise on both speeds.
    lag = 1.0 - np.exp(-sample_dt / 0.15)
    twist = lfilter([lag], [1.0, lag - 1.0], commands, axis=0)
    twist[:, 1] *= yaw_efficiency
    twist *= 1.0 + rng.normal(0.0, [0.03, 0.05], size=(n, 2))
    twist[:, 1] += rng.normal(0.0, 0.02, size=n)
    windows = twist.reshape(n_windows, samples, 2)
    dt = np.full(samples, sample_dt)
    paths = integrate_twists(windows, dt)
    # Where each window starts in the log's frame: the whole log integrated as one sequence.
    starts = np.vstack([np.zeros(3), integrate_twists(twist, sample_dt)[samples - 1 : -1 : samples]])
    paths = paths + rng.normal(0.0, [0.01, 0.01, 0.005], size=paths.shape)
    cmd_windows = commands.reshape(n_windows, samples, 2)
    told_to_move = (np.abs(cmd_windows[..., 0]).max(axis=1) > 0.05) | (np.abs(cmd_windows[..., 1]).max(axis=1) > 0.1)
    source = f"synthetic-teleop(seed={seed})"
    window_time = samples * sample_dt
    return [
        MotionPrimitive(
            commands=cmd_windows[i],
            dt=dt,
            path=paths[i],
            source=source,
            start_time=i * window_time,
            start_pose=(float(starts[i, 0]), float(starts[i, 1]), float(starts[i, 2])),
        )
        for i in np.flatnonzero(told_to_move)
    ]
