"""``mplog bench synth``: how fast ``mplog synth`` writes a log, against the simulated time (the command runs
``mplog.sim.synth`` itself; this module holds its target and its line on the benchmarks page)."""

from __future__ import annotations

from typing import Any

SYNTH_TARGET_RTF = 1.0
"""Target: synthesizing a log at the default lidar resolution runs faster than real time."""


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench synth``: the real-time factor and where the time went."""
    s = doc["summary"]
    split = ", ".join(f"{name} {100 * seconds / s['wall_time']:.0f}%" for name, seconds in doc["split"].items())
    return f"{s['duration'] / s['wall_time']:.2f}x real time ({s['duration']:g} s in {s['wall_time']:.1f} s); {split}"
