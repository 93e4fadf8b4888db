"""``mplog bench extract``: extract's wall time against bare KISS-ICP over the same scans (target <= 1.15)."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Annotated

import typer

from mplog.cli import options
from mplog.cli.bench import bench


@bench.command("extract")
def bench_extract(
    bag: Annotated[
        Path | None, typer.Option("--bag", help="Bag to extract (default: synthesize the lab log, delete it after).")
    ] = None,
    duration: Annotated[float, typer.Option("--duration", help="Seconds of the synthesized lab log.")] = 200.0,
    seed: int = options.SEED,
    world: str = options.WORLD,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """Wall time of `mplog extract` against bare KISS-ICP register_frame over the same decoded scans."""
    from dataclasses import asdict

    from mplog.bench.extract import OVERHEAD_TARGET, benchmark_extract
    from mplog.bench.record import write_bench
    from mplog.progress import task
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
    typer.echo(
        f"extract: {b.scans} scans in {b.extract_seconds:.2f} s = {b.scans_per_second:.1f} scans/s; bare KISS-ICP "
        f"register_frame over the same scans {b.bare_register:.2f} s ({b.scans / b.bare_register:.1f} scans/s); "
        f"ratio {b.ratio:.3f} (target <= {OVERHEAD_TARGET:g}: {verdict}); extract's split: {split} "
        f"(register_frame inside extract {b.register_in_extract:.2f} s, floor returns left out)"
    )
    if output is not None:
        write_bench(output, "extract", 1, {"bag": source, **asdict(b), "ratio": b.ratio})
