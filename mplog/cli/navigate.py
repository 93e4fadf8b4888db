"""``mplog navigate``: drive to a goal in the DART simulation: adaptive MPs (``--planner mp``), the move_base DWA
baseline (``dwa``) or the Nav2 MPPI baseline (``mppi``).

Every navigator takes the same task (world, robot, start, goal, faults, time limit, tolerance, seed) and
writes the same result (``mplog.run``); the adaptive one is ``mplog.adapt.navigate.run_adaptive``, the
baselines ``mplog.baseline.run_dwa`` and ``mplog.baseline.mppi.run_mppi``.
"""

from __future__ import annotations

from pathlib import Path

import typer

from mplog.cli import options
from mplog.cli.app import app

PLANNERS = ("mp", "dwa", "mppi")
ROBOT = typer.Option(None, "--robot", help="Robot: a built-in name or a .toml; default the library's (else jackal).")
LOCALIZATIONS = ("ground-truth", "wheel-odometry", "kiss-icp")

PLANNER = typer.Option(
    "mp",
    "--planner",
    help="mp: adaptive motion primitives (needs --library); dwa: move_base with DWA; mppi: Nav2 with MPPI.",
)
LIBRARY = typer.Option(None, "--library", help="Library the mp planner plans with and adapts (mplog.library).")
START = typer.Option((0.0, 0.0, 0.0), "--start", help="Start X Y YAW (metres, radians); default the origin facing +x.")
GOAL = typer.Option(..., "--goal", help="Goal X Y in metres.")
TIME_LIMIT = typer.Option(20.0, "--time-limit", help="Simulated seconds before the run is stopped.")
OUTPUT = typer.Option(Path("run.json"), "--output", "-o", help="Result file to write (mplog.run JSON).")
LOG = typer.Option(None, "--log", help="Also write the run as a rosbag2 MCAP that mplog extract reads.")
PLOT = typer.Option(None, "--plot", help="Also draw the driven path and the wheel speeds (PNG).")
SAVE_LIBRARY = typer.Option(None, "--save-library", help="mp: write the library as adapted by the run here.")
LOCALIZATION = typer.Option(
    "ground-truth",
    "--localization",
    help="mp: where the robot's pose comes from: ground-truth (the simulator's), wheel-odometry (encoders) or "
    "kiss-icp (simulated VLP-16).",
)
POSE_NOISE = typer.Option(
    (0.0, 0.0), "--pose-noise", help="mp, ground-truth localization: Gaussian noise SIGMA_XY (m) SIGMA_YAW (rad)."
)
BASELINE_LOCALIZATION = typer.Option(
    "wheel-odometry",
    "--baseline-localization",
    help="dwa, mppi: wheel-odometry (encoders, the default), ground-truth or kiss-icp (simulated VLP-16, 1 degree).",
)
BATCH_SIZE = typer.Option(2000, "--batch-size", help="mppi: sampled trajectories per control cycle (Nav2's 2000).")
PLAN_TOLERANCE = typer.Option(0.15, "--plan-tolerance", help="mp: plans aim this close to the goal (m).")
CONSISTENCY_XY = typer.Option(0.09, "--consistency-xy", help="mp: CCDMP/CCCMP position threshold (m).")
CONSISTENCY_YAW = typer.Option(0.17, "--consistency-yaw", help="mp: CCDMP/CCCMP heading threshold (rad).")
PROMOTE_AT = typer.Option(2, "--promote-at", help="mp: a candidate with this many votes becomes a cluster.")
DISABLE_AT = typer.Option(-2, "--disable-at", help="mp: a cluster whose votes fall to this is disabled.")
VOTE_CAP = typer.Option(3, "--vote-cap", help="mp: votes never rise above this.")
AZIMUTH_STEP = typer.Option(
    0.2, "--azimuth-step", help="mp, kiss-icp: degrees between the simulated VLP-16's firings (0.2 as the real one)."
)
NO_ADAPT = typer.Option(False, "--no-adapt", help="mp: replan from the observed pose but never vote (for comparison).")
EXECUTION = typer.Option(
    "replan",
    "--execution",
    help="mp: replan (after every primitive) or paper (drive the plan on, replan after an inconsistent primitive).",
)


@app.command("navigate")
def navigate_command(
    goal: tuple[float, float] = GOAL,
    planner: str = PLANNER,
    library: Path = LIBRARY,
    world: str = options.WORLD,
    robot: str = ROBOT,
    start: tuple[float, float, float] = START,
    fault: list[str] = options.FAULT,
    faults_file: Path = options.FAULTS_FILE,
    time_limit: float = TIME_LIMIT,
    xy_tolerance: float = options.XY_TOLERANCE,
    stop_tolerance: float = options.STOP_TOLERANCE,
    seed: int = options.SEED,
    output: Path = OUTPUT,
    log: Path = LOG,
    plot: Path = PLOT,
    save_library: Path = SAVE_LIBRARY,
    localization: str = LOCALIZATION,
    pose_noise: tuple[float, float] = POSE_NOISE,
    baseline_localization: str = BASELINE_LOCALIZATION,
    batch_size: int = BATCH_SIZE,
    plan_tolerance: float = PLAN_TOLERANCE,
    consistency_xy: float = CONSISTENCY_XY,
    consistency_yaw: float = CONSISTENCY_YAW,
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
    refuse_overwriting_inputs([library, faults_file], [output, log, plot, save_library])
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
    with task(f"navigate ({planner}, simulated s)", total=time_limit, unit="s") as advance:
        if planner == "dwa":
            from mplog.baseline import run_dwa

            result = run_dwa(the_task, log=log, on_progress=advance, localization=baseline_localization)
        elif planner == "mppi":
            result = _run_mppi(the_task, log, advance, baseline_localization, batch_size)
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
            result = run_adaptive(the_task, lib, settings, localizer, log=log, on_progress=advance)
    if library is not None:
        from dataclasses import replace

        from mplog.provenance import file_record

        result = replace(result, inputs={**result.inputs, "library": file_record(library)})
    written = [result.save(output)]
    if log is not None:
        written.append(log)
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

    if name not in LOCALIZATIONS:
        raise InputError(f"--localization must be one of {', '.join(LOCALIZATIONS)}, got '{name}'")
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
