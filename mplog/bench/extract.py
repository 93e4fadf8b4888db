"""``mplog bench extract``: what ``mplog extract`` costs beyond KISS-ICP itself.

In one run, the whole of ``mplog extract`` (read, decode, odometry, map, primitives, outputs) is
timed on a bag, and then bare KISS-ICP: ``register_frame`` alone, with the same settings, over the
same decoded scans (all their points, normalised times), the decoding left out of its clock. The
ratio of the two is the pipeline's overhead; the target is at most ``OVERHEAD_TARGET``.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mplog.bench.record import Measured
from mplog.extraction import ExtractOptions, extract, write_outputs
from mplog.io.bag import open_bag
from mplog.io.messages import message_time
from mplog.io.pointcloud import scan_decoder
from mplog.io.topics import choose_scan_topic
from mplog.odometry.lidar import kiss_config, normalised_times
from mplog.progress import task

OVERHEAD_TARGET = 1.15


@dataclass(frozen=True)
class ExtractBenchmark:
    scans: int
    extract_seconds: float
    """Wall time of extract plus writing its outputs."""
    stages: dict[str, float]
    """extract's own split (read, odometry, map, primitives, write)."""
    register_in_extract: float
    """Seconds inside register_frame during extract (its scans have the floor left out)."""
    bare_register: float
    """Seconds of bare register_frame over the same decoded scans."""

    @property
    def ratio(self) -> float:
        return self.extract_seconds / self.bare_register

    @property
    def scans_per_second(self) -> float:
        return self.scans / self.extract_seconds


def bare_kiss_seconds(bag_path: str | Path, options: ExtractOptions) -> tuple[int, float]:
    """Scans and seconds spent in bare KISS-ICP ``register_frame`` over the bag's decoded scans."""
    from kiss_icp.kiss_icp import KissICP

    kiss = KissICP(kiss_config(options.odometry))
    spent, scans = 0.0, 0
    with open_bag(bag_path) as bag:
        choice = choose_scan_topic(bag, options.scan_topic)
        assert choice is not None
        decode = scan_decoder(choice.topic.msgtype)
        with task("bench: bare KISS-ICP", choice.topic.count) as advance:
            for _, receive, msg in bag.messages([choice.topic.name]):
                scan = decode(msg, message_time(msg, receive, options.clock))
                times, _ = normalised_times(scan, options.odometry.deskew)
                start = time.perf_counter()
                kiss.register_frame(scan.points, np.zeros(0) if times is None else times)
                spent += time.perf_counter() - start
                scans += 1
                advance()
    return scans, spent


def benchmark_extract(bag_path: str | Path, options: ExtractOptions | None = None) -> ExtractBenchmark:
    """Time extract (with its outputs, into a temporary folder) and then bare KISS-ICP on one bag."""
    options = options or ExtractOptions()
    with tempfile.TemporaryDirectory(prefix="mplog-bench-extract-") as folder:
        start = time.perf_counter()
        result = extract(bag_path, options)
        write_outputs(result, Path(folder))
        extract_seconds = time.perf_counter() - start
    scans, bare = bare_kiss_seconds(bag_path, options)
    stages = {k: v for k, v in result.summary["timings"].items() if k != "total_extract"}
    return ExtractBenchmark(
        scans=scans,
        extract_seconds=extract_seconds,
        stages=stages,
        register_in_extract=float(result.summary["scans"].get("register_seconds", float("nan"))),
        bare_register=bare,
    )


def extract_bench(bag: Path | None, duration: float, seed: int, world: str) -> Measured:
    """``mplog bench extract``: ``benchmark_extract`` on ``bag``, or on a synthesized ``world`` log of ``duration``
    seconds (deleted afterwards); its ratio against the target and extract's split."""
    from mplog.robot import Robot
    from mplog.sim.synth import SynthSettings, synthesize
    from mplog.world import World

    source = str(bag) if bag is not None else f"synthesized {world} log of {duration:g} s, seed {seed}"
    with tempfile.TemporaryDirectory(prefix="mplog-bench-extract-bag-") as folder:
        if bag is None:
            settings = SynthSettings(world=World.load(world), robot=Robot.load("jackal"), duration=duration, seed=seed)
            with task("bench: synthesize (simulated s)", total=duration, unit="s") as advance:
                bag = synthesize(settings, Path(folder) / "bench.mcap", on_progress=advance).output
        b = benchmark_extract(bag)
    verdict = "met" if b.ratio <= OVERHEAD_TARGET else "MISSED"
    split = ", ".join(f"{k} {v:.2f} s" for k, v in b.stages.items())
    line = (
        f"extract: {b.scans} scans in {b.extract_seconds:.2f} s = {b.scans_per_second:.1f} scans/s; bare KISS-ICP "
        f"register_frame over the same scans {b.bare_register:.2f} s ({b.scans / b.bare_register:.1f} scans/s); "
        f"ratio {b.ratio:.3f} (target <= {OVERHEAD_TARGET:g}: {verdict}); extract's split: {split} "
        f"(register_frame inside extract {b.register_in_extract:.2f} s, floor returns left out)"
    )
    return Measured("extract", 1, [line], {"bag": source, **asdict(b), "ratio": b.ratio})


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench extract``."""
    return (
        f"ratio {doc['ratio']:.3f}; {doc['scans']} scans in {doc['extract_seconds']:.1f} s "
        f"({doc['scans'] / doc['extract_seconds']:.1f} scans/s), bare register_frame {doc['bare_register']:.1f} s"
    )
