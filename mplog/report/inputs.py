"""What a report is made from: one log's commands, trajectory and what else it carries.

Kept free of bag reading, so the estimates and figures can be driven from any source (an extract
output folder, a bag, or a simulator record in the tests).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from mplog.geometry import FloatArray
from mplog.grid import OccupancyGrid
from mplog.primitives.library import Library
from mplog.primitives.primitive import MotionPrimitive
from mplog.timeseries import Commands, Trajectory, WheelSpeeds


@dataclass(frozen=True)
class LogData:
    """One log, ready to be estimated and drawn."""

    name: str
    """A short name for titles and legends."""
    source: str
    """Where it came from (a bag, an extract folder)."""
    trajectory: Trajectory
    commands: Commands
    """Empty where the log has none to compare the motion with (``commands_kind``)."""
    localization: str
    """How the trajectory was obtained (``kiss-icp``, ``given``, ...): said in the report."""
    smoothing: float = 0.0
    """Seconds of the local quadratic fit the trajectory has been through (``mplog extract --smooth``)."""
    pitch: FloatArray | None = None
    """The base's pitch (rad) at the trajectory's poses where known: motion on slopes is left out."""
    primitives: tuple[MotionPrimitive, ...] = ()
    library: Library | None = None
    """The log's MP library where one was made (``mplog cluster``); else the report clusters ``primitives``."""
    grid: OccupancyGrid | None = None
    joint_states: WheelSpeeds | None = None
    """The wheel encoders' view, where the bag has joint states: shown, labelled, never estimated from."""
    truth: dict[str, Any] | None = None
    """The simulator's ``mplog.truth`` document where the bag carries one: shown, never estimated from."""
    commands_kind: str = "sent"
    """``sent`` (commands to compare the motion with), ``measured twist`` (an odometry's own twist stood in for
    them) or ``none``: only ``sent`` can be judged."""

    @property
    def judgeable(self) -> bool:
        """Whether the log has commands that were sent, to compare the motion with."""
        return self.commands_kind == "sent" and len(self.commands) > 0
