"""The simulator's truth about a synthesized log, in the report's quantities: for checks, never for estimates."""

from __future__ import annotations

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

    @classmethod
    def from_truth(cls, truth: dict[str, Any], max_wheel_speed: float) -> TruthValues:
        """From the body of a bag's ``mplog.truth`` document."""
        f = Faults.from_dict({k: v for k, v in truth.get("faults", {}).items() if k in Faults.names()})
        fl, fr, rl, rr = f.wheel_radius_scales

        def cap(value: float | None) -> float | None:
            return value if value is not None and value < max_wheel_speed else None

        return cls(f.describe(), cap(f.left_speed_cap), cap(f.right_speed_cap), (fl + rl) / (fr + rr), f.payload_kg)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)
