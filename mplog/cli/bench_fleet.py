"""``mplog bench fleet``: the Dask engine against a plain loop, and 1 worker against more, on one fleet."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Annotated

import typer

from mplog.cli import options
from mplog.cli.bench import bench


@bench.command("fleet")
def bench_fleet(
    logs: Annotated[
        list[Path] | None,
        typer.Argument(help="A fleet (folders FLEET/ROBOT/..., bags or a manifest CSV); default: synthesize one."),
    ] = None,
    robots: Annotated[int, typer.Option("--robots", help="Robots of the synthesized fleet.")] = 4,
    days: Annotated[int, typer.Option("--days", help="Days (logs per robot) of the synthesized fleet.")] = 5,
    duration: Annotated[float, typer.Option("--duration", help="Seconds per synthesized log.")] = 6.0,
    azimuth_step: Annotated[
        float, typer.Option("--azimuth-step", help="Lidar azimuth step (degrees) of the synthesized logs.")
    ] = 2.0,
    workers: Annotated[
        int, typer.Option("--workers", help="Worker processes of the largest local cluster timed (1 is timed too).")
    ] = 2,
    repeats: Annotated[int, typer.Option("--repeats", help="Times each way is run (medians are reported).")] = 1,
    bootstrap: Annotated[int, typer.Option("--bootstrap", help="Bootstrap refits behind each estimate.")] = 50,
    seed: int = options.SEED,
    output: Path | None = options.BENCH_OUTPUT,
) -> None:
    """Extract the same logs with a plain loop and with mplog fleet extract on 1 and --workers workers: wall time, task
    CPU, the speed-up over 1 worker and the engine's overhead over the loop. Wall times depend on the load."""
    import os

    from mplog.bench.fleet import summarize, time_dask, time_loop
    from mplog.bench.record import write_bench
    from mplog.errors import InputError
    from mplog.fleet.inputs import collect_logs
    from mplog.fleet.store import FleetSettings

    counts = sorted({1, workers})
    if repeats < 1 or workers < 1:
        raise InputError("--repeats and --workers must be at least 1")
    settings = FleetSettings(bootstrap=bootstrap, seed=seed)
    with tempfile.TemporaryDirectory(prefix="mplog-bench-fleet-") as folder:
        if logs:
            fleet = collect_logs(logs)
        else:
            from mplog.robot import Robot
            from mplog.sim.fleet import synthesize_fleet
            from mplog.sim.lidar import Vlp16
            from mplog.sim.synth import SynthSettings
            from mplog.world import World

            base = SynthSettings(
                world=World.load("lab"),
                robot=Robot.load("jackal"),
                duration=duration,
                seed=seed,
                lidar=Vlp16(azimuth_step_deg=azimuth_step),
            )
            synthesize_fleet(base, robots, days, Path(folder))
            fleet = collect_logs([Path(folder) / "manifest.csv"])
        timings = []
        for _ in range(repeats):
            timings.append(time_loop(fleet, settings))
            typer.echo(f"loop: {timings[-1].wall:.1f} s wall, {timings[-1].task_cpu:.1f} s task CPU")
            for count in counts:
                timings.append(time_dask(fleet, settings, count))
                t = timings[-1]
                typer.echo(f"{t.how}: {t.wall:.1f} s wall, {t.task_cpu:.1f} s task CPU, {t.failed} failed")
    summary = summarize(timings)
    speedups = ", ".join(f"{h} {s:.2f}x" for h, s in summary["speedup_over_1_worker"].items())
    overhead = summary["overhead_of_1_worker_over_loop"]
    load = os.getloadavg()[0]
    typer.echo(
        f"{len(fleet)} logs: speed-up over 1 worker: {speedups}; engine overhead over the loop "
        f"{100 * overhead:+.0f}% (1 worker); load {load:.1f} (wall times depend on it)"
    )
    if output is not None:
        body = {"logs": len(fleet), "workers": workers, "repeats": repeats, "load": load}
        write_bench(output, "fleet", 1, {**body, "timings": [t.to_dict() for t in timings], "summary": summary})
