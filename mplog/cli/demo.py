"""``mplog demo``: the whole pipeline on built-in data, one readable step after another, into one folder.

Each step prints what it wrote. Later stages (extract, cluster, plan, verify, report) append their
steps here as they land.
"""

from __future__ import annotations

from pathlib import Path

import typer

from mplog.cli import options
from mplog.cli.app import app

DEMO_OUTPUT = typer.Option(Path("mplog-demo"), "--output", "-o", help="Folder the demo writes everything into.")
DEMO_DURATION = typer.Option(45.0, "--duration", help="Simulated seconds of the synthesized teleop log.")


@app.command()
def demo(output: Path = DEMO_OUTPUT, duration: float = DEMO_DURATION, seed: int = options.SEED) -> None:
    """Run mplog end to end on built-in data (the lab world, a Jackal) and print what each step wrote."""
    from mplog.progress import task
    from mplog.robot import Robot
    from mplog.sim.synth import SynthSettings, synthesize
    from mplog.world import World

    output.mkdir(parents=True, exist_ok=True)
    typer.echo(f"mplog demo: writing into {output}/")

    # 1. A log to learn from: a healthy Jackal teleoperated around the lab, as a rosbag2 MCAP.
    healthy = SynthSettings(world=World.load("lab"), robot=Robot.load("jackal"), duration=duration, seed=seed)
    with task("demo: synthesize a healthy log (simulated s)", total=healthy.duration, unit="s") as advance:
        log = synthesize(healthy, output / "healthy.mcap", on_progress=advance)
    typer.echo(f"1. synthesized a healthy teleop log: {log.describe()}")

    # 2. Where the robot went, the lab's map and the motions it made, from the log alone: mplog extract.
    from mplog.extraction import extract, write_outputs

    extracted = extract(log.output)
    folder = output / "extract"
    write_outputs(extracted, folder)
    s = extracted.summary
    typer.echo(
        f"2. extracted {log.output.name} into {folder}/: {s['trajectory']['poses']} poses over "
        f"{s['trajectory']['path_length']:.1f} m (trajectory.tum), map.pgm + map.yaml, "
        f"{len(extracted.primitives or [])} motion primitives (primitives.json), summary.json, results.mcap"
    )

    typer.echo(
        f"mplog demo: done; open {log.output} and {folder / 'results.mcap'} in Foxglove, "
        f"or check the trajectory with: mplog eval {folder / 'trajectory.tum'} --gt {log.output}"
    )
