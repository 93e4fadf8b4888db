"""The experiments' shared expensive step: a healthy teleop log, its extraction and the library, cached.

The paper teleoperated a healthy Jackal for 200 s in its lab, localized it with lidar and clustered the
motion primitives into 40. Here ``mplog synth`` drives the simulated Jackal in ``lab`` (seeded scripted
teleop), ``mplog extract`` recovers the trajectory with KISS-ICP and cuts the motion primitives, and
``build_library`` clusters them aiming at ``clusters`` (the paper's 40; the median preference gives far fewer on
these logs). The result goes into a cache folder named by a hash of everything it depends on
(``HealthyLogSpec`` and the mplog version), whose ``spec.json`` is written last: a folder without it is an
interrupted build and is made again.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from mplog import __version__
from mplog.errors import InputError
from mplog.io.jsonfile import read_document, write_document
from mplog.primitives.library import Library
from mplog.progress import task

SPEC_FORMAT_VERSION = 1
MIN_DURATION = 10.0
"""Seconds: a shorter log holds too few motion primitives to plan with."""


@dataclass(frozen=True)
class HealthyLogSpec:
    """Everything the healthy log and its library depend on; the same spec gives the same library."""

    world: str = "lab"
    duration: float = 200.0
    """Simulated seconds of teleop (the paper's 200 s)."""
    seed: int = 0
    azimuth_step: float = 1.0
    """Degrees between VLP-16 firings: 1 degree (360 columns) keeps the bag a fraction of the default's size
    (``mplog bench synth`` prints a bag's size) while KISS-ICP still tracks it (``mplog bench planar --azimuth-step``
    measures how well)."""
    clusters: int = 40
    robot: str = "jackal"
    odometry_threads: int = 1
    """KISS-ICP threads for the extraction: one makes the library repeatable bit for bit (``OdometryConfig``)."""

    def __post_init__(self) -> None:
        if not self.duration >= MIN_DURATION:
            raise InputError(f"healthy log duration {self.duration:g} s: give at least {MIN_DURATION:g} s")
        if self.clusters < 1:
            raise InputError(f"--clusters must be at least 1, got {self.clusters}")
        if not self.azimuth_step > 0:
            raise InputError(f"--azimuth-step must be positive degrees, got {self.azimuth_step}")

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "mplog_version": __version__}

    @property
    def key(self) -> str:
        """Folder name in the cache: readable, and unique to the spec and the mplog version."""
        digest = hashlib.sha1(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()[:10]
        return f"healthy-{self.world}-{self.duration:g}s-seed{self.seed}-{digest}"


@dataclass(frozen=True)
class HealthyLog:
    spec: HealthyLogSpec
    folder: Path
    library: Library
    cached: bool
    """Whether the library came from the cache (nothing was synthesized or extracted)."""
    build_seconds: float
    """Wall seconds this call took (synthesis and extraction, or only loading)."""

    @property
    def bag(self) -> Path:
        return self.folder / "healthy.mcap"

    @property
    def library_file(self) -> Path:
        return self.folder / "extract" / "library.json"

    def to_dict(self) -> dict[str, Any]:
        """What every experiment's report says of its library (each adds what it needs)."""
        return {
            "spec": self.spec.to_dict(),
            "primitives": self.library.member_count,
            "clusters": len(self.library),
            "cached": self.cached,
        }

    def describe(self) -> str:
        source = "cached" if self.cached else f"built in {self.build_seconds:.0f} s"
        members = self.library.member_count
        return (
            f"healthy {self.spec.world} log ({self.spec.duration:g} s, seed {self.spec.seed}): {members} motion "
            f"primitives in {len(self.library)} clusters ({source}, {self.library_file})"
        )


def healthy_library(spec: HealthyLogSpec, cache: str | Path) -> HealthyLog:
    """The library of ``spec``'s healthy log, from ``cache`` or built there (with progress bars)."""
    from mplog.extraction import ExtractOptions, extract, learn_library, write_outputs
    from mplog.odometry.lidar import OdometryConfig
    from mplog.primitives.cluster import ClusterSettings
    from mplog.robot import Robot
    from mplog.sim.lidar import Vlp16
    from mplog.sim.synth import SynthSettings, synthesize
    from mplog.world import World

    start = time.perf_counter()
    folder = Path(cache) / spec.key
    marker = folder / "spec.json"
    if marker.is_file():
        stored = read_document(marker, "experiment_cache", SPEC_FORMAT_VERSION)
        if stored.get("spec") == spec.to_dict():
            cached = Library.load(folder / "extract" / "library.json")
            return HealthyLog(spec, folder, cached, True, time.perf_counter() - start)
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    robot = Robot.load(spec.robot)
    settings = SynthSettings(
        world=World.load(spec.world),
        robot=robot,
        duration=spec.duration,
        seed=spec.seed,
        lidar=Vlp16(azimuth_step_deg=spec.azimuth_step),
    )
    with task("synthesize the healthy log (simulated s)", total=spec.duration, unit="s") as advance:
        log = synthesize(settings, folder / "healthy.mcap", on_progress=advance)
    extracted = extract(log.output, ExtractOptions(odometry=OdometryConfig(threads=spec.odometry_threads)))
    library = learn_library(extracted, folder / "extract", ClusterSettings(clusters=spec.clusters), robot)
    if library is None:
        raise InputError(f"the healthy log {log.output} gave no motion primitives; give a longer --duration")
    write_outputs(extracted, folder / "extract", library)
    write_document(marker, "experiment_cache", SPEC_FORMAT_VERSION, {"spec": spec.to_dict()})
    return HealthyLog(spec, folder, library, False, time.perf_counter() - start)
