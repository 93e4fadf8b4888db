"""``mplog navigate``: drive to a goal in the DART simulation: adaptive MPs (``--planner mp``), the move_base DWA
baseline (``dwa``) or the Nav2 MPPI baseline (``mppi``).

Every navigator takes the same task (world, robot, start, goal, faults, time limit, tolerance, seed) and
writes the same result (``mplog.run``); the adaptive one is ``mplog.adapt.navigate.run_adaptive``, the
baselines ``mplog.baseline.run_dwa`` and ``mplog.baseline.mppi.run_mppi``.
"""

from __future__ import annotations

from pathlib import Path

import typer

from mplog import defaults
from mplog.cli import options
from mplog.cli.app import app

PLANNERS = ("mp", "dwa", "mppi")
MP = "Adaptive motion primitives (--planner mp)"
BASELINES = "Baselines (--planner dwa, mppi)"
ROBOT = typer.Option(None, "--robot", help="Robot: a built-in name or a .toml; default the library's (else jackal).")

PLANNER = typer.Option(
    "mp",
    "--planner",
    help="mp: adaptive motion primitives (needs --library); dwa: move_base with DWA; mppi: Nav2 with MPPI.",
)
LIBRARY = typer.Option(
    None, "--library", help="Library the mp planner plans with and adapts (mplog.library).", rich_help_panel=MP
)
START = typer.Option((0.0, 0.0, 0.0), "--start", help="Start X Y YAW (metres, radians); default the origin facing +x.")
OUTPUT = typer.Option(Path("run.json"), "--output", "-o", help="Result file to write (mplog.run JSON).")
PLOT = typer.Option(None, "--plot", help="Also draw the driven path and the wheel speeds (PNG).")
SAVE_LIBRARY = typer.Option(
    None, "--save-library", help="Write the library as adapted by the run here.", rich_help_panel=MP
)
POSE_NOISE = typer.Option(
    (0.0, 0.0),
    "--pose-noise",
    help="With ground-truth localization: Gaussian noise SIGMA_XY (m) SIGMA_YAW (rad).",
    rich_help_panel=MP,
)
BATCH_SIZE = typer.Option(
    2000, "--batch-size", help="mppi: sampled trajectories per control cycle (Nav2's 2000).", rich_help_panel=BASELINES
)
PLAN_TOLERANCE = typer.Option(
    0.15, "--plan-tolerance", help="Plans aim this close to the goal (m).", rich_help_panel=MP
)
AZIMUTH_STEP = typer.Option(
    0.2,
    "--azimuth-step",
    help="With kiss-icp localization: degrees between the simulated VLP-16's firings (0.2 as the real one).",
    rich_help_panel=MP,
)
PROMOTE_AT = typer.Option(
    defaults.PROMOTE_AT,
    "--promote-at",
    help="A candidate with this many votes becomes a cluster.",
    rich_help_panel=MP,
)
DISABLE_AT = typer.Option(
    defaults.DISABLE_AT,
    "--disable-at",
    help="A cluster whose votes fall to this is disabled.",
    rich_help_panel=MP,
)
VOTE_CAP = typer.Option(defaults.VOTE_CAP, "--vote-cap", help="Votes never rise above this.", rich_help_panel=MP)
NO_ADAPT = typer.Option(
    False, "--no-adapt", help="Replan from the observed pose but never vote (for comparison).", rich_help_panel=MP
)
EXECUTION = typer.Option(
    "replan",
    "--execution",
    help="replan (after every primitive) or paper (drive the plan on, replan after an inconsistent primitive).",
    rich_help_panel=MP,
)


def _mp(option):  # -> typer's OptionInfo
    """A shared option, shown in the mp planner's panel of ``navigate --help``."""
    from copy import copy

    panelled = copy(option)
    panelled.rich_help_panel = MP
    return panelled


@app.command("navigate", context_settings=options.GOAL_ARGS)
def navigate_command(
    ctx: typer.Context,
    goal: tuple[float, float] = options.GOAL,
    goal_yaw: float = options.GOAL_YAW,
    planner: str = PLANNER,
    library: Path = LIBRARY,
    world: str = options.WORLD,
    robot: str = ROBOT,
    start: tuple[float, float, float] = START,
    fault: list[str] = options.FAULT,
    faults_file: Path = options.FAULTS_FILE,
    time_limit: float = options.TIME_LIMIT,
    xy_tolerance: float = options.XY_TOLERANCE,
    stop_tolerance: float = options.STOP_TOLERANCE,
    seed: int = options.SEED,
    output: Path = OUTPUT,
    mcap: Path = options.MCAP,
    plot: Path = PLOT,
    save_library: Path = SAVE_LIBRARY,
    localization: str = options.LOCALIZATION,
    pose_noise: tuple[float, float] = POSE_NOISE,
    batch_size: int = BATCH_SIZE,
    plan_tolerance: float = PLAN_TOLERANCE,
    consistency_xy: float = _mp(options.CONSISTENCY_XY),
    consistency_yaw: float = _mp(options.CONSISTENCY_YAW),
    promote_at: int = PROMOTE_AT,
    disable_at: int = DISABLE_AT,
    vote_cap: int = VOTE_CAP,
    no_adapt: bool = NO_ADAPT,
    execution: str = EXECUTION,
    fail_on_miss: bool = options.FAIL_ON_MISS,
    azimuth_step: float = AZIMUTH_STEP,
) -> None:
    """Navigate to --goal in the simulation under --fault ...: adaptive MPs (mp), move_base + DWA or Nav2 + MPPI."""
    from mplog.errors import InputError
    from mplog.io.atomic import refuse_overwriting_inputs
    from mplog.progress import task
    from mplog.robot import Robot
    from mplog.sim.run_result import NavigationTask
    from mplog.world import World

    if planner not in PLANNERS:
        raise InputError(f"--planner must be one of {', '.join(PLANNERS)}, got '{planner}'")
    if len(options.goal_from_options(goal, ctx.args, goal_yaw)) > 2:
        raise InputError("navigate drives to a position: it takes --goal X Y, not a goal heading (plan takes one)")
    localization = options.localization_for(localization, "ground-truth" if planner == "mp" else "wheel-odometry")
    refuse_overwriting_inputs([library, faults_file], [output, mcap, plot, save_library])
    lib = None
    if planner == "mp":
        if library is None:
            raise InputError(
                "--planner mp needs --library LIBRARY.json (mplog cluster or mplog library from-kinematics)"
            )
        from mplog.primitives.library import Library

        lib = Library.load(library)
    elif save_library is not None:
        raise InputError(f"--save-library is for --planner mp: the {planner} baseline has no library to adapt")
    bot = Robot.load(robot) if robot is not None else (lib.robot if lib is not None else Robot.load("jackal"))
    the_task = NavigationTask(
        world=World.load(world),
        robot=bot,
        goal=goal,
        start=start,
        faults=options.faults_from_options(faults_file, fault),
        time_limit=time_limit,
        xy_tolerance=xy_tolerance,
        stop_tolerance=stop_tolerance,
        seed=seed,
    )
    if the_task.world.note:
        typer.echo(f"note: {the_task.world.note}", err=True)
    with task(f"navigate ({planner}, simulated s)", total=time_limit, unit="s") as advance:
        if planner == "dwa":
            from mplog.baseline import run_dwa

            result = run_dwa(the_task, log=mcap, on_progress=advance, localization=localization)
        elif planner == "mppi":
            result = _run_mppi(the_task, mcap, advance, localization, batch_size)
        else:
            assert lib is not None
            from mplog.adapt.navigate import navigator_settings, run_adaptive

            settings = navigator_settings(
                plan_tolerance=plan_tolerance,
                consistency_xy=consistency_xy,
                consistency_yaw=consistency_yaw,
                promote_at=promote_at,
                disable_at=disable_at,
                vote_cap=vote_cap,
                adapt=not no_adapt,
                execution=execution,
            )
            localizer = _localizer(localization, pose_noise, azimuth_step, the_task)
            result = run_adaptive(the_task, lib, settings, localizer, log=mcap, on_progress=advance)
    if library is not None:
        from dataclasses import replace

        from mplog.provenance import file_record

        result = replace(result, inputs={**result.inputs, "library": file_record(library)})
    written = [result.save(output)]
    if mcap is not None:
        written.append(mcap)
    if save_library is not None:
        assert lib is not None
        written.append(lib.save(save_library))
    if plot is not None:
        from mplog.adapt.plot import plot_run

        plans = result.details.get("plans") or []
        planned = plans[0]["poses"] if plans else None
        written.append(plot_run(plot, result, planned=planned, world=the_task.world))
    adaptation = result.details.get("adaptation")
    extra = ""
    if adaptation is not None:
        extra = (
            f"; {adaptation['upvotes']} upvotes, {adaptation['downvotes']} downvotes, candidates born "
            f"{adaptation['candidates_born'] or 'none'}, promoted {adaptation['candidates_promoted'] or 'none'}, "
            f"disabled {adaptation['clusters_disabled'] or 'none'}"
        )
    typer.echo(f"{result.describe()}{extra} -> " + ", ".join(str(w) for w in written))
    if fail_on_miss and (result.collided or not result.success):
        raise typer.Exit(1)


def _run_mppi(the_task, log: Path | None, advance, localization: str, batch_size: int):  # -> RunResult
    from mplog.baseline.mppi import run_mppi
    from mplog.baseline.mppi.settings import MppiSettings
    from mplog.baseline.navigator import default_calibration

    calibration = default_calibration(the_task.robot)
    settings = MppiSettings.for_robot(the_task.robot, calibration.track_scale, batch_size=batch_size)
    return run_mppi(
        the_task, localization=localization, log=log, on_progress=advance, settings=settings, calibration=calibration
    )


def _localizer(name: str, pose_noise: tuple[float, float], azimuth_step: float, the_task):  # -> Localizer
    import numpy as np

    from mplog import localization
    from mplog.errors import InputError

    rng = np.random.default_rng(the_task.seed)
    if name == "kiss-icp":
        if any(pose_noise):
            raise InputError(
                "--pose-noise adds noise to the ground truth; it does not apply to --localization kiss-icp"
            )
        from mplog.sim.lidar import Vlp16

        return localization.LidarLocalizer(the_task.world, the_task.robot, rng, Vlp16(azimuth_step_deg=azimuth_step))
    if any(pose_noise):
        if name != "ground-truth":
            raise InputError("--pose-noise adds noise to the ground truth; it applies to --localization ground-truth")
        return localization.NoisyGroundTruth(pose_noise[0], pose_noise[1], rng)
    return localization.localizer_for(name, the_task)
