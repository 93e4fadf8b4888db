"""How every run ends, whoever drives: a zero twist held for ``STOP_TIME`` so the robot comes to rest, and the
true end pose (what success is judged on) is where it stands still. move_base and Nav2 publish a zero
velocity when they stop too; judging one navigator at rest and another mid-motion would tilt a comparison."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mplog.sim.dart_robot import SkidSteerSim
    from mplog.sim.run_log import RunLog

STOP_TIME = 0.5
"""Seconds of a zero command after a run stops (goal, time limit or abort), for the robot to come to rest."""


def come_to_rest(sim: SkidSteerSim, sent: list[tuple[float, float, float]], run_log: RunLog | None = None) -> float:
    """Send the zero twist (appended to ``sent``, and to ``run_log``'s commands and states) and hold it for
    ``STOP_TIME``; returns the simulated time at which the robot was told to stop."""
    stop_from = sim.time
    sent.append((stop_from, 0.0, 0.0))
    chunk = sim.step(0.0, 0.0, STOP_TIME)
    if run_log is not None:
        run_log.command(stop_from, 0.0, 0.0)
        run_log.states(chunk)
    return stop_from
