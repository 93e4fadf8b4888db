"""``mplog bench fleet`` (``fleet_bench``): what the Dask engine costs and gains over extracting a fleet's logs one
after another.

The same logs three ways, each into a fresh fleet folder: a plain loop calling the task function
(``mplog.fleet.task.process_log``) in this process, then ``mplog fleet extract`` on a LocalCluster of each
worker count asked for. Wall time (includes starting the cluster and each worker's first imports) and the
tasks' own CPU time are reported; the speed-up is the 1-worker wall time over each one's, the engine's overhead
is the 1-worker wall time over the loop's.
"""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from mplog.bench.record import Measured
from mplog.errors import InputError
from mplog.fleet.inputs import FleetLog, collect_logs
from mplog.fleet.store import FleetSettings, content_hash, log_folder

SPEEDUP_TARGET = 1.8
"""Target: 2 workers extract the fleet at least 1.8 times faster than 1."""
OVERHEAD_TARGET = 0.05
"""Target: 1 worker of the engine takes under 5% longer than a plain loop."""


@dataclass(frozen=True)
class FleetTiming:
    how: str
    """``loop`` or ``dask, N workers``."""
    workers: int
    wall: float
    task_cpu: float
    failed: int

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def time_loop(logs: Sequence[FleetLog], settings: FleetSettings) -> FleetTiming:
    """Every log through the task function, one after another, in this process."""
    from mplog.fleet.task import process_log

    with tempfile.TemporaryDirectory(prefix="mplog-bench-fleet-loop-") as folder:
        start = time.perf_counter()
        outcomes = [
            process_log(str(log.path), str(log_folder(Path(folder), content_hash(log.path), settings)), settings)
            for log in logs
        ]
        wall = time.perf_counter() - start
    return FleetTiming("loop", 1, wall, sum(o.seconds for o in outcomes), sum(not o.ok for o in outcomes))


def time_dask(logs: Sequence[FleetLog], settings: FleetSettings, workers: int) -> FleetTiming:
    """``mplog fleet extract`` on a fresh LocalCluster of ``workers`` processes, into a fresh fleet folder."""
    from mplog.fleet.extract import fleet_extract

    with tempfile.TemporaryDirectory(prefix="mplog-bench-fleet-dask-") as folder:
        run = fleet_extract(list(logs), Path(folder), settings, workers=workers)
    return FleetTiming(f"dask, {workers} workers", workers, run.wall_seconds, run.task_cpu_seconds, len(run.failed))


def summarize(timings: Sequence[FleetTiming]) -> dict[str, Any]:
    """Speed-up of every Dask run over the 1-worker one and the 1-worker run's overhead over the loop (medians
    over repeats of each)."""
    import statistics

    def median_wall(how: str) -> float | None:
        walls = [t.wall for t in timings if t.how == how]
        return statistics.median(walls) if walls else None

    one = median_wall("dask, 1 workers")
    loop = median_wall("loop")
    hows = list(dict.fromkeys(t.how for t in timings))
    walls = {how: median_wall(how) for how in hows}
    return {
        "median_wall": walls,
        "speedup_over_1_worker": {h: one / w for h, w in walls.items() if one and w and h.startswith("dask")},
        "overhead_of_1_worker_over_loop": (one / loop - 1.0) if one and loop else None,
    }


@dataclass(frozen=True)
class SynthesizedFleet:
    """The fleet the bench synthesizes where it is given none: lab logs of the Jackal."""

    robots: int = 4
    days: int = 5
    """Logs per robot."""
    duration: float = 6.0
    """Seconds per log."""
    azimuth_step: float = 2.0
    """Degrees between the simulated VLP-16's firings."""

    def write(self, folder: Path, seed: int) -> list[FleetLog]:
        """Synthesize the fleet into ``folder``; its logs, as its manifest lists them."""
        from mplog.robot import Robot
        from mplog.sim.fleet import synthesize_fleet
        from mplog.sim.lidar import Vlp16
        from mplog.sim.synth import SynthSettings
        from mplog.world import World

        base = SynthSettings(
            world=World.load("lab"),
            robot=Robot.load("jackal"),
            duration=self.duration,
            seed=seed,
            lidar=Vlp16(azimuth_step_deg=self.azimuth_step),
        )
        synthesize_fleet(base, self.robots, self.days, folder)
        return collect_logs([folder / "manifest.csv"])


def fleet_bench(
    logs: Sequence[Path] | None,
    synthesized: SynthesizedFleet,
    workers: int,
    repeats: int,
    settings: FleetSettings,
    echo: Callable[[str], None],
) -> Measured:
    """``mplog bench fleet``: the same logs (``logs``, or a ``synthesized`` fleet) through a plain loop and through
    ``mplog fleet extract`` on 1 and ``workers`` workers, ``repeats`` times; ``echo`` gets a line per way as it
    ends, the result the summary."""
    counts = sorted({1, workers})
    if repeats < 1 or workers < 1:
        raise InputError("--repeats and --workers must be at least 1")
    with tempfile.TemporaryDirectory(prefix="mplog-bench-fleet-") as folder:
        fleet = collect_logs(list(logs)) if logs else synthesized.write(Path(folder), settings.seed)
        timings = []
        for _ in range(repeats):
            timings.append(time_loop(fleet, settings))
            echo(f"loop: {timings[-1].wall:.1f} s wall, {timings[-1].task_cpu:.1f} s task CPU")
            for count in counts:
                timings.append(time_dask(fleet, settings, count))
                t = timings[-1]
                echo(f"{t.how}: {t.wall:.1f} s wall, {t.task_cpu:.1f} s task CPU, {t.failed} failed")
    summary = summarize(timings)
    speedups = ", ".join(f"{h} {s:.2f}x" for h, s in summary["speedup_over_1_worker"].items())
    overhead = summary["overhead_of_1_worker_over_loop"]
    load = os.getloadavg()[0]
    line = (
        f"{len(fleet)} logs: speed-up over 1 worker: {speedups}; engine overhead over the loop "
        f"{100 * overhead:+.0f}% (1 worker); load {load:.1f} (wall times depend on it)"
    )
    body = {"logs": len(fleet), "workers": workers, "repeats": repeats, "load": load}
    return Measured("fleet", 1, [line], {**body, "timings": [t.to_dict() for t in timings], "summary": summary})


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench fleet``."""
    s = doc["summary"]
    speedups = ", ".join(
        f"{how.removeprefix('dask, ')} {x:.2f}x"
        for how, x in s["speedup_over_1_worker"].items()
        if how != "dask, 1 workers"
    )
    overhead = s["overhead_of_1_worker_over_loop"]
    over = "not measured" if overhead is None else f"{100 * overhead:+.0f}%"
    return f"{doc['logs']} logs: over 1 worker {speedups}; engine overhead over the loop {over}"
