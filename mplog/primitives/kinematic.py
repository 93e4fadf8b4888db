"""Designed motion primitives: forward kinematics of the nominal unicycle model.

These are the paper's "control-sampling motion primitives": a grid of constant commands (v, w),
each held for K samples and integrated with the ideal model a planner oblivious to degradation
would assume. A library of them is the baseline the learned libraries are compared with.

The integration is exact for a twist held constant over a sample (an arc, or a line when w = 0),
so the result does not depend on a step size.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from mplog.defaults import DEFAULT_SAMPLE_DT, DEFAULT_SAMPLES, DEFAULT_SPEEDS, DEFAULT_TURN_RATES
from mplog.errors import ConfigError
from mplog.geometry import FloatArray, wrap_angle
from mplog.primitives.library import Library
from mplog.primitives.primitive import MotionPrimitive
from mplog.robot import Robot


def integrate_twists(twists: ArrayLike, dt: ArrayLike) -> FloatArray:
    """Poses (..., K, 3) reached after each of K twists (..., K, 2) held for ``dt`` (..., K) seconds.

    Poses are relative to the start pose. Broadcasts over leading dimensions, so one call moves a
    whole batch of primitives (or a whole log, as one long sequence).
    """
    twists = np.asarray(twists, dtype=float)
    dt = np.broadcast_to(np.asarray(dt, dtype=float), twists.shape[:-1])
    v, w = twists[..., 0], twists[..., 1]
    dyaw = w * dt
    yaw = np.cumsum(dyaw, axis=-1)
    # Each sample moves along the chord of its arc: length v*dt*sinc(dyaw/2), in the mean heading.
    chord = v * dt * np.sinc(dyaw / (2.0 * np.pi))
    mid = yaw - 0.5 * dyaw
    x = np.cumsum(chord * np.cos(mid), axis=-1)
    y = np.cumsum(chord * np.sin(mid), axis=-1)
    return np.stack([x, y, wrap_angle(yaw)], axis=-1)


def control_sampled_primitives(
    speeds: Sequence[float] = DEFAULT_SPEEDS,
    turn_rates: Sequence[float] = DEFAULT_TURN_RATES,
    samples: int = DEFAULT_SAMPLES,
    sample_dt: float = DEFAULT_SAMPLE_DT,
) -> list[MotionPrimitive]:
    """One MP per (v, w) of the grid, each held for ``samples`` samples; standing still is left out."""
    if samples < 1 or not sample_dt > 0:
        raise ConfigError(
            f"designed primitives need one or more samples of positive length, got {samples} x {sample_dt} s"
        )
    grid = [(float(v), float(w)) for v in speeds for w in turn_rates if not (v == 0 and w == 0)]
    if not grid:
        raise ConfigError("the v, w grid holds no motion (only v = 0, w = 0); give other speeds or turn rates")
    twists = np.repeat(np.asarray(grid)[:, None, :], samples, axis=1)
    dt = np.full(samples, sample_dt)
    paths = integrate_twists(twists, dt)
    return [MotionPrimitive(commands=t, dt=dt, path=p, source="kinematics") for t, p in zip(twists, paths, strict=True)]


def check_within_limits(robot: Robot, primitives: Sequence[MotionPrimitive]) -> None:
    """A ConfigError if a designed command asks more than the robot's speed or wheel speed limits."""
    for mp in primitives:
        for v, w in mp.commands:
            wheels = robot.twist_to_wheel_speeds(v, w)
            if abs(v) > robot.max_linear_speed or abs(w) > robot.max_angular_speed:
                raise ConfigError(
                    f"command v={v:g} m/s, w={w:g} rad/s exceeds {robot.name}'s limits "
                    f"({robot.max_linear_speed:g} m/s, {robot.max_angular_speed:g} rad/s)"
                )
            if np.max(np.abs(wheels)) > robot.max_wheel_speed:
                raise ConfigError(
                    f"command v={v:g} m/s, w={w:g} rad/s needs {np.max(np.abs(wheels)):.1f} rad/s at a wheel, "
                    f"more than {robot.name}'s {robot.max_wheel_speed:g} rad/s"
                )


def designed_library(
    robot: Robot,
    speeds: Sequence[float] = DEFAULT_SPEEDS,
    turn_rates: Sequence[float] = DEFAULT_TURN_RATES,
    samples: int = DEFAULT_SAMPLES,
    sample_dt: float = DEFAULT_SAMPLE_DT,
) -> Library:
    """A library with one cluster per control-sampled primitive of the nominal model (kind ``designed``)."""
    primitives = control_sampled_primitives(speeds, turn_rates, samples, sample_dt)
    check_within_limits(robot, primitives)
    settings = {
        "model": "unicycle",
        "speeds": [float(v) for v in speeds],
        "turn_rates": [float(w) for w in turn_rates],
        "samples": samples,
        "sample_dt": sample_dt,
    }
    library = Library(clusters=[], robot=robot, kind="designed", settings=settings, provenance={"sources": []})
    for mp in primitives:
        library.add_cluster(mp)
    library.record("from-kinematics", primitives=len(primitives))
    return library
