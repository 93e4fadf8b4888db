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
LOG = typer.Option(None, "--log", help="Also write the run as a rosbag2 MCAP (commands, ground truth, wheels, plan).")
WORLD = typer.Option(
    None,
    "--world",
    help="World to replay in; default the one the plan was planned on (refused if it differs from that one).",
)
ROBOT = typer.Option(
    None, "--robot", help="Robot to replay with; default the plan's own (refused if it differs from that one)."
)
XY_TOLERANCE = typer.Option(0.25, "--xy-tolerance", help="The goal counts as reached within this distance (m).")
CONSISTENCY_XY = typer.Option(
    None, "--consistency-xy", help="CCDMP position threshold (m) a step's motion must keep; default the measured 0.09"
)
CONSISTENCY_YAW = typer.Option(
    None,
    "--consistency-yaw",
    help="CCDMP heading threshold (rad) a step's motion must keep; default the measured 0.17",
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
    log: Path = LOG,
    xy_tolerance: float = XY_TOLERANCE,
    consistency_xy: float = CONSISTENCY_XY,
    consistency_yaw: float = CONSISTENCY_YAW,
    fail_on_miss: bool = options.FAIL_ON_MISS,
) -> None:
    """Replay a plan's commands open loop in the DART simulation (under --fault ...) and report each step."""
    from dataclasses import replace

    from mplog.adapt.consistency import ConsistencySettings
    from mplog.adapt.verify import verify_plan, write_verification
    from mplog.io.atomic import refuse_overwriting_inputs
    from mplog.planning.plan import Plan
    from mplog.progress import task
    from mplog.provenance import replay_robot, replay_world
    from mplog.sim.run_result import NavigationTask

    refuse_overwriting_inputs([plan, faults_file], [output, plot, log])
    the_plan = Plan.load(plan)
    consistency = ConsistencySettings()
    if consistency_xy is not None:
        consistency = replace(consistency, xy=consistency_xy, candidate_xy=consistency_xy)
    if consistency_yaw is not None:
        consistency = replace(consistency, yaw=consistency_yaw, candidate_yaw=consistency_yaw)
    the_task = NavigationTask(
        world=replay_world(plan, the_plan.planned_on, world),
        robot=replay_robot(plan, the_plan.planned_on, robot),
        goal=the_plan.goal[:2],
        start=tuple(the_plan.start),  # type: ignore[arg-type]
        faults=options.faults_from_options(faults_file, fault),
        time_limit=max(the_plan.duration, 1e-3),
        xy_tolerance=xy_tolerance,
    )
    with task("verify: replaying the plan (simulated s)", total=the_plan.duration, unit="s") as advance:
        verification = verify_plan(the_plan, the_task, consistency, log=log, on_progress=advance)
    written = write_verification(verification, output, plot)
    if log is not None:
        written.append(log)
    typer.echo(f"{verification.describe()} -> " + ", ".join(str(w) for w in written))
    if fail_on_miss and (verification.run.collided or not verification.run.success):
        raise typer.Exit(1)
