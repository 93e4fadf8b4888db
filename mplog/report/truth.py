"""The simulator's truth about a synthesized log, in the report's quantities: for checks, never for estimates."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from mplog.sim.faults import Faults


@dataclass(frozen=True)
class TruthValues:
    """What the estimates should find on a synthesized log."""

    faults: str
    """The faults in words (``Faults.describe``)."""
    left_cap: float | None
    right_cap: float | None
    """rad/s, None for no cap below the robot's own top speed."""
    radius_ratio: float
    """Mean rolling radius scale of the left wheels over the right's."""
    payload_kg: float
    onsets: tuple[float, ...] = ()
    """Seconds since the log's start at which a scheduled fault starts (``FaultSchedule.start``)."""

    @classmethod
    def from_truth(cls, truth: dict[str, Any], max_wheel_speed: float) -> TruthValues:
        """From the body of a bag's ``mplog.truth`` document; a scheduled fault counts with the value it ends
        the log with."""
        doc = truth.get("faults", {})
        scheduled = Faults.from_dict({k: v for k, v in doc.items() if k in (*Faults.names(), "schedule")})
        f = scheduled.at(math.inf, max_wheel_speed)
        fl, fr, rl, rr = f.wheel_radius_scales

        def cap(value: float | None) -> float | None:
            return value if value is not None and value < max_wheel_speed else None

        return cls(
            scheduled.describe(),
            cap(f.left_speed_cap),
            cap(f.right_speed_cap),
            (fl + rl) / (fr + rr),
            f.payload_kg,
            tuple(sorted({s.start for s in scheduled.schedule})),
        )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)
