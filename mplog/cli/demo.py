"""``mplog demo``: the whole pipeline on built-in data, one readable step after another, into one folder.

Each step prints what it wrote. Later stages (extract, cluster, plan, verify, report) append their
steps here as they land.
"""

from __future__ import annotations

from pathlib import Path

import typer

from mplog.cli import options
from mplog.cli.app import app
from mplog.text import counted

DEMO_OUTPUT = typer.Option(Path("mplog-demo"), "--output", "-o", help="Folder the demo writes everything into.")
DEMO_GOAL = (3.0, 2.0)
MIN_DURATION = 20.0
DEMO_DURATION = typer.Option(45.0, "--duration", help="Simulated seconds of the synthesized teleop log.")


@app.command()
def demo(output: Path = DEMO_OUTPUT, duration: float = DEMO_DURATION, seed: int = options.SEED) -> None:
    """Run mplog end to end on built-in data (the lab world, a Jackal) and print what each step wrote."""
    from mplog.errors import InputError
    from mplog.progress import task
    from mplog.robot import Robot
    from mplog.sim.synth import SynthSettings, synthesize
    from mplog.world import World

    if duration < MIN_DURATION:
        raise InputError(
            f"--duration {duration:g} s is too short: the demo plans with the motions of its log, and logs shorter "
            f"than {MIN_DURATION:g} s hold too few of them"
        )
    output.mkdir(parents=True, exist_ok=True)
    typer.echo(f"mplog demo: writing into {output}/")

    # 1. A log to learn from: a healthy Jackal teleoperated around the lab, as a rosbag2 MCAP.
    healthy = SynthSettings(world=World.load("lab"), robot=Robot.load("jackal"), duration=duration, seed=seed)
    with task("demo: synthesize a healthy log (simulated s)", total=healthy.duration, unit="s") as advance:
        log = synthesize(healthy, output / "healthy.mcap", on_progress=advance)
    typer.echo(f"1. synthesized a healthy teleop log: {log.describe()}")

    # 2. Where the robot went, the lab's map and the motions it made, from the log alone: mplog extract.
    #    The primitives are clustered into a library with affinity propagation, as mplog cluster does.
    from mplog.extraction import extract, learn_library, write_outputs

    extracted = extract(log.output)
    folder = output / "extract"
    library = learn_library(extracted, folder)
    if library is None:
        raise InputError(f"the demo log {log.output} gave no motion primitives to cluster")
    write_outputs(extracted, folder, library)
    s = extracted.summary
    typer.echo(
        f"2. extracted {log.output.name} into {folder}/: {s['trajectory']['poses']} poses over "
        f"{s['trajectory']['path_length']:.1f} m (trajectory.tum), map.pgm + map.yaml, "
        f"{len(extracted.primitives or [])} motion primitives (primitives.json) in "
        f"{counted(len(library) if library else 0, 'cluster')} (library.json), summary.json, results.mcap"
    )

    # 3. A plan made of the motions the robot really made, on the map it saw: mplog plan.
    from mplog.planning.pipeline import plan_from_files, write_plan_outputs

    planned = plan_from_files(folder / "library.json", goal=DEMO_GOAL, map_file=folder / "map.yaml")
    write_plan_outputs(planned, output / "plan.json", plot=output / "plan.png")
    p = planned.plan
    typer.echo(
        f"3. planned (0, 0) -> {DEMO_GOAL} with the library on the extracted map: {len(p.steps)} primitives, "
        f"{p.length:.2f} m, {p.duration:.1f} s expected, {p.expansions} expansions in "
        f"{1000 * p.planning_time:.0f} ms (plan.json, plan.png)"
    )

    # 4. Is the plan any good on a degraded robot? Replay it in DART healthy and with the left side capped
    #    (the plan misses), then navigate adaptively under that fault (votes, candidates, replanning).
    from mplog.adapt.demo import DEMO_FAULTS, verify_under_fault

    typer.echo(f"4. verifying the plan in DART, healthy and under {DEMO_FAULTS.describe()}, then navigating:")
    for line in verify_under_fault(library, World.load("lab"), output / "verify", DEMO_GOAL, DEMO_FAULTS, p):
        typer.echo(f"   {line}")

    # 5. What is wrong with the robot, from a log alone: a log of the degraded robot, reported against the
    #    healthy one (mplog report).
    from mplog.report.run import report_logs

    degraded = SynthSettings(
        world=healthy.world, robot=healthy.robot, duration=duration, seed=seed + 1, faults=DEMO_FAULTS
    )
    with task("demo: synthesize a degraded log (simulated s)", total=degraded.duration, unit="s") as advance:
        degraded_log = synthesize(degraded, output / "degraded.mcap", on_progress=advance)
    report = report_logs(degraded_log.output, output / "report", reference=folder, robot=healthy.robot, seed=seed)
    typer.echo(f"5. synthesized a log under {DEMO_FAULTS.describe()} ({degraded_log.output.name}) and reported on it")
    typer.echo(f"   against the healthy one: {report.verdict.sentence}")
    typer.echo(f"   report: {output / 'report' / 'report.md'} (report.json, figures)")

    typer.echo(
        f"mplog demo: done; open {log.output} and {folder / 'results.mcap'} in Foxglove, "
        f"or check the trajectory with: mplog eval {folder / 'trajectory.tum'} --gt {log.output}"
    )
