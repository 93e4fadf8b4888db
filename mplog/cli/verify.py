"""``mplog verify PLAN.json``: replay a plan open loop in DART under faults and compare step by step."""

from __future__ import annotations

from pathlib import Path

import typer

from mplog.cli import options
from mplog.cli.app import app

PLAN = typer.Argument(..., help="The plan to replay (mplog.plan JSON, from mplog plan).")
OUTPUT = typer.Option(Path("verify.json"), "--output", "-o", help="Result file to write (mplog.run JSON).")
PLOT = typer.Option(
    None, "--plot", help="Also draw planned against executed path and expected against actual wheel speeds (PNG)."
)
WORLD = typer.Option(
    None,
    "--world",
    help="World to replay in (a name, a .toml, or a MAP.yaml); default the one the plan was planned on (refused if "
    "it differs from that one).",
)
ROBOT = typer.Option(
    None, "--robot", help="Robot to replay with; default the plan's own (refused if it differs from that one)."
)


@app.command("verify")
def verify_command(
    plan: Path = PLAN,
    world: str = WORLD,
    robot: str = ROBOT,
    fault: list[str] = options.FAULT,
    faults_file: Path = options.FAULTS_FILE,
    output: Path = OUTPUT,
    plot: Path = PLOT,
    mcap: Path = options.MCAP,
    xy_tolerance: float = options.XY_TOLERANCE,
    consistency_xy: float = options.CONSISTENCY_XY,
    consistency_yaw: float = options.CONSISTENCY_YAW,
    fail_on_miss: bool = options.FAIL_ON_MISS,
) -> None:
    """Replay a plan's commands open loop in the DART simulation (under --fault ...) and report each step."""
    from mplog.adapt.consistency import ConsistencySettings
    from mplog.adapt.verify import verify_plan, write_verification
    from mplog.io.atomic import refuse_overwriting_inputs
    from mplog.planning.plan import Plan
    from mplog.progress import task
    from mplog.provenance import replay_robot, replay_world
    from mplog.sim.run_result import NavigationTask

    refuse_overwriting_inputs([plan, faults_file], [output, plot, mcap])
    the_plan = Plan.load(plan)
    consistency = ConsistencySettings(consistency_xy, consistency_yaw, consistency_xy, consistency_yaw)
    the_task = NavigationTask(
        world=replay_world(plan, the_plan.planned_on, world),
        robot=replay_robot(plan, the_plan.planned_on, robot),
        goal=the_plan.goal[:2],
        start=tuple(the_plan.start),
        faults=options.faults_from_options(faults_file, fault),
        time_limit=max(the_plan.duration, 1e-3),
        xy_tolerance=xy_tolerance,
    )
    if the_task.world.note:
        typer.echo(f"note: {the_task.world.note}", err=True)
    with task("verify: replaying the plan (simulated s)", total=the_plan.duration, unit="s") as advance:
        verification = verify_plan(the_plan, the_task, consistency, log=mcap, on_progress=advance)
    written = write_verification(verification, output, plot, the_task.world)
    if mcap is not None:
        written.append(mcap)
    typer.echo(f"{verification.describe()} -> " + ", ".join(str(w) for w in written))
    if fail_on_miss and (verification.run.collided or not verification.run.success):
        raise typer.Exit(1)
