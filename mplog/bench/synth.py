"""``mplog bench synth``: how fast ``mplog synth`` writes a log, against the simulated time, split into DART, teleop,
ray casting and writing (the bench runs ``mplog.sim.synth`` itself into a temporary folder)."""

from __future__ import annotations

import tempfile
from dataclasses import asdict
from pathlib import Path
from typing import Any

from mplog.bench.record import Measured
from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.world import World

SYNTH_TARGET_RTF = 1.0
"""Target: synthesizing a log at the default lidar resolution runs faster than real time."""


def synth_bench(
    world: World, robot: Robot, duration: float, seed: int, azimuth_step: float, fmt: str, faults: Faults
) -> Measured:
    """Synthesize ``duration`` seconds into a temporary bag of format ``fmt`` (deleted afterwards) and time it."""
    from mplog.io.bag_writer import BAG_FORMATS, bag_format_for
    from mplog.progress import task
    from mplog.sim.lidar import Vlp16
    from mplog.sim.synth import SynthSettings, synthesize

    fmt = bag_format_for(f"bench{BAG_FORMATS.get(fmt, '')}", fmt)
    settings = SynthSettings(
        world=world,
        robot=robot,
        duration=duration,
        seed=seed,
        faults=faults,
        lidar=Vlp16(azimuth_step_deg=azimuth_step),
    )
    with (
        tempfile.TemporaryDirectory(prefix="mplog-bench-synth-") as folder,
        task("bench synth (simulated s)", total=settings.duration, unit="s") as advance,
    ):
        s = synthesize(settings, Path(folder) / f"bench{BAG_FORMATS[fmt]}", fmt, on_progress=advance)
    split = {"DART": s.timings["sim"], "teleop": s.timings["driver"], "ray casting": s.timings["lidar"]}
    split["messages + writing"] = s.timings["write"]
    split["other"] = s.wall_time - sum(split.values())
    scans = s.counts["/velodyne_points"]
    verdict = "met" if s.real_time_factor > SYNTH_TARGET_RTF else "MISSED"
    parts = ", ".join(f"{name} {seconds:.2f} s" for name, seconds in split.items())
    line = (
        f"synth: {s.duration:g} s simulated in {s.wall_time:.1f} s = {s.real_time_factor:.2f}x real time "
        f"(target > {SYNTH_TARGET_RTF:g}x: {verdict}); DART alone {s.duration / s.timings['sim']:.0f}x real time; "
        f"split: {parts}; per scan {1e3 * s.timings['lidar'] / scans:.1f} ms ray casting, "
        f"{1e3 * s.timings['write'] / scans:.1f} ms writing; bag {s.size_bytes / 1e6:.0f} MB ({s.format})"
    )
    return Measured("synth", 1, [line], {"settings": settings.truth(), "summary": asdict(s), "split": split})


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench synth``: the real-time factor and where the time went."""
    s = doc["summary"]
    split = ", ".join(f"{name} {100 * seconds / s['wall_time']:.0f}%" for name, seconds in doc["split"].items())
    return f"{s['duration'] / s['wall_time']:.2f}x real time ({s['duration']:g} s in {s['wall_time']:.1f} s); {split}"
