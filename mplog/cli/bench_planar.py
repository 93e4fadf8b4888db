"""``mplog bench planar``: lidar odometry on a planar lidar against the 3D one, on the same synthesized drive."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Annotated

import typer

from mplog.cli import options
from mplog.cli.bench import bench


@bench.command("planar")
def bench_planar(
    duration: Annotated[float, typer.Option("--duration", help="Seconds of the synthesized lab log.")] = 60.0,
    azimuth_step: Annotated[
        float, typer.Option("--azimuth-step", help="Lidar azimuth step in degrees (the planar lidar's too).")
    ] = 0.4,
    world: str = options.WORLD,
    seed: int = options.SEED,
    output: Path | None = options.BENCH_OUTPUT,
) -> None:
    """ATE and motion-primitive path error of KISS-ICP on the VLP-16 and on a planar lidar (its +1 degree
    laser as a LaserScan) over the same drive, both against the simulator's ground truth."""
    from mplog.bench.planar import measure, planar_from_vlp16
    from mplog.bench.record import write_bench
    from mplog.robot import Robot
    from mplog.sim.lidar import Vlp16
    from mplog.sim.synth import SynthSettings, synthesize
    from mplog.world import World

    settings = SynthSettings(
        world=World.load(world),
        robot=Robot.load("jackal"),
        duration=duration,
        seed=seed,
        lidar=Vlp16(azimuth_step_deg=azimuth_step),
    )
    with tempfile.TemporaryDirectory(prefix="mplog-bench-planar-") as folder:
        vlp = synthesize(settings, Path(folder) / "vlp16.mcap").output
        planar = planar_from_vlp16(vlp, Path(folder) / "planar.mcap", azimuth_step)
        results = [measure(vlp, "VLP-16 (3D)"), measure(planar, "planar (LaserScan)")]
    for r in results:
        typer.echo(
            f"{r.lidar}: {r.scans} scans, ATE {100 * r.ate_rmse:.1f} cm, yaw {r.yaw_rmse_deg:.2f} deg; "
            f"{r.primitives} primitives, path error median {100 * r.mp_error_median:.1f} cm, "
            f"95th percentile {100 * r.mp_error_p95:.1f} cm; {r.register_ms:.1f} ms a scan (CPU-bound, load distorts)"
        )
    if output is not None:
        doc = {"world": world, "duration": duration, "azimuth_step": azimuth_step, "seed": seed}
        doc["results"] = [r.to_dict() for r in results]
        write_bench(output, "planar", 1, doc)
