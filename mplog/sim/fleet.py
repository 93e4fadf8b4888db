"""A simulated fleet: R robots x D daily logs, degradations that develop over the days, and a manifest.

Robots take turns at three histories: healthy throughout; the left tyres losing 1% of their rolling
radius a day from a start day (a slow puncture); the left motor capped from a start day on (a failing
driver). Each robot and day has its own seed, so every log differs in its drive while the fleet repeats
from its seed. The logs are short (20 s) and the lidar a tenth of a VLP-16's resolution (2 degrees), so a
fleet stays small; coarser makes KISS-ICP drift in the lab world (``mplog bench planar --azimuth-step`` measures
it at a resolution).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable
from dataclasses import dataclass, replace
from datetime import datetime, timedelta, timezone
from pathlib import Path
from typing import Any

from mplog.errors import InputError
from mplog.io.atomic import write_text
from mplog.io.jsonfile import write_document
from mplog.sim.faults import Faults
from mplog.sim.synth import SynthSettings, synthesize

HISTORIES = ("healthy", "tyre", "motor")
TYRE_LOSS_PER_DAY = 0.01
WEAK_MOTOR_CAP = 4.5
"""rad/s: below the 6.6 rad/s the scripted teleop commands, so the cap shows in every log."""
FIRST_DAY = datetime(2026, 1, 5, 8, 0, tzinfo=timezone.utc)


@dataclass(frozen=True)
class FleetRobot:
    name: str
    history: str
    start_day: int | None
    """The day the degradation starts (the last healthy day for the tyre); None when healthy."""

    def faults(self, day: int) -> Faults:
        if self.start_day is None or day < self.start_day:
            return Faults()
        if self.history == "tyre":
            scale = 1.0 - TYRE_LOSS_PER_DAY * (day - self.start_day)
            return Faults(wheel_radius_scale_fl=scale, wheel_radius_scale_rl=scale)
        return Faults(left_speed_cap=WEAK_MOTOR_CAP)


def plan_fleet(robots: int, days: int) -> list[FleetRobot]:
    """Who degrades how and from when: the histories in turn, starts spread over the later days."""
    if robots < 1 or days < 4:
        raise InputError(f"a fleet needs at least 1 robot and 4 days (2 healthy reference days), got {robots}, {days}")
    plan = []
    for i in range(robots):
        history = HISTORIES[i % len(HISTORIES)]
        start = None if history == "healthy" else 2 + (i // len(HISTORIES) + (i % len(HISTORIES)) - 1) % (days - 3)
        plan.append(FleetRobot(f"robot{i + 1:02d}", history, start))
    return plan


def synthesize_fleet(
    base: SynthSettings,
    robots: int,
    days: int,
    output: Path,
    on_log: Callable[[], None] | None = None,
) -> list[FleetRobot]:
    """Write ``output/ROBOT/dayNN.mcap`` for every robot and day, ``manifest.csv`` and ``fleet_truth.json``."""
    plan = plan_fleet(robots, days)
    rows = io.StringIO()
    writer = csv.writer(rows, lineterminator="\n")
    writer.writerow(("path", "robot", "recorded_at"))
    for index, robot in enumerate(plan):
        for day in range(days):
            seed = base.seed * 100_000 + index * 1000 + day
            path = Path(robot.name) / f"day{day:02d}.mcap"
            synthesize(
                replace(base, seed=seed, faults=robot.faults(day)),
                output / path,
                "mcap",
                custom_data={"robot_name": robot.name},
            )
            writer.writerow((path.as_posix(), robot.name, (FIRST_DAY + timedelta(days=day)).isoformat()))
            if on_log is not None:
                on_log()
    write_text(output / "manifest.csv", rows.getvalue())
    write_document(output / "fleet_truth.json", "fleet_truth", 1, {"robots": [_truth(r, days) for r in plan]})
    return plan


def _truth(robot: FleetRobot, days: int) -> dict[str, Any]:
    onset = None if robot.start_day is None else (FIRST_DAY + timedelta(days=robot.start_day)).isoformat()
    return {
        "robot": robot.name,
        "history": robot.history,
        "onset": onset,
        "faults": [robot.faults(day).describe() for day in range(days)],
    }
