"""``mplog plan``: A* over the library's motion primitives, from a start to a goal, on a map or a world."""

from __future__ import annotations

from pathlib import Path

import typer

from mplog.cli import options
from mplog.cli.app import app

LIBRARY = typer.Option(
    ..., "--library", help="Library to plan with (mplog.library; or an mplog.primitives file, all enabled)."
)
OUTPUT = typer.Option(Path("plan.json"), "--output", "-o", help="Plan file to write (mplog.plan JSON).")
MAP_FILE = typer.Option(None, "--map", help="Map to plan on: a map_server MAP.yaml (with its PGM).")
WORLD = typer.Option(None, "--world", help="Or plan on a world's ground truth: lab, open or a .toml file.")
START = typer.Option((0.0, 0.0, 0.0), "--start", help="Start X Y YAW (metres, radians); default the origin facing +x.")
PLOT = typer.Option(None, "--plot", help="Also draw the plan on the map into this PNG.")
PENALTY = typer.Option(None, "--penalty", help="Start from a saved beta penalty grid (mplog.penalty).")
ROBOT = typer.Option(
    None, "--robot", help="Robot whose footprint is checked; default the library's own (jackal for MP files)."
)
PLAN_TOLERANCE = typer.Option(0.25, "--plan-tolerance", help="Plans aim this close to the goal (m).")
YAW_TOLERANCE = typer.Option(
    0.35, "--yaw-tolerance", help="...and within this heading error (rad), when a goal heading is given."
)
COST = typer.Option("length", "--cost", help="Edge cost: length (m, the paper's) or time (s).")
TURN_PENALTY = typer.Option(0.1, "--turn-penalty", help="Added cost per radian turned.")
HEURISTIC = typer.Option(
    "grid", "--heuristic", help="grid (obstacle-aware lower bound), euclidean (straight line) or none; all admissible."
)
HEURISTIC_CELL = typer.Option(0.2, "--heuristic-cell", help="Coarse cell (m) of the grid heuristic.")
HEURISTIC_WEIGHT = typer.Option(
    1.05,
    "--heuristic-weight",
    help="Weighted A*: plans cost at most this times the optimum; 1 is plain A* (with --escalate-after 0).",
)
ESCALATE_AFTER = typer.Option(
    5000, "--escalate-after", help="Expansions after which the weight becomes --escalated-weight (0: never)."
)
ESCALATED_WEIGHT = typer.Option(
    1.15, "--escalated-weight", help="The heuristic weight of a search past --escalate-after expansions."
)
XY_CELL = typer.Option(0.15, "--xy-cell", help="Closed-set cell size (m).")
YAW_BINS = typer.Option(72, "--yaw-bins", help="Closed-set heading bins.")
MAX_EXPANSIONS = typer.Option(200_000, "--max-expansions", help="Give up after this many expansions.")
SEARCH_TIME_LIMIT = typer.Option(10.0, "--search-time-limit", help="Give up after this many seconds of search.")
UNKNOWN = typer.Option("blocked", "--unknown", help="Unknown map cells are 'blocked' or 'free'.")


@app.command("plan", context_settings=options.GOAL_ARGS)
def plan_command(
    ctx: typer.Context,
    library: Path = LIBRARY,
    goal: tuple[float, float] = options.GOAL,
    output: Path = OUTPUT,
    map_file: Path = MAP_FILE,
    world: str = WORLD,
    start: tuple[float, float, float] = START,
    goal_yaw: float = options.GOAL_YAW,
    plot: Path = PLOT,
    mcap: Path = options.MCAP,
    penalty: Path = PENALTY,
    robot: str = ROBOT,
    plan_tolerance: float = PLAN_TOLERANCE,
    yaw_tolerance: float = YAW_TOLERANCE,
    cost: str = COST,
    turn_penalty: float = TURN_PENALTY,
    heuristic: str = HEURISTIC,
    heuristic_cell: float = HEURISTIC_CELL,
    heuristic_weight: float = HEURISTIC_WEIGHT,
    escalate_after: int = ESCALATE_AFTER,
    escalated_weight: float = ESCALATED_WEIGHT,
    xy_cell: float = XY_CELL,
    yaw_bins: int = YAW_BINS,
    max_expansions: int = MAX_EXPANSIONS,
    search_time_limit: float = SEARCH_TIME_LIMIT,
    unknown: str = UNKNOWN,
    resolution: float = options.RESOLUTION,
) -> None:
    """Plan a path made of the library's motion primitives, with the commands that drive it."""
    from mplog.planning.astar import PlannerSettings
    from mplog.planning.pipeline import plan_from_files, write_plan_outputs
    from mplog.progress import task

    goal_xy_yaw = options.goal_from_options(goal, ctx.args, goal_yaw)
    settings = PlannerSettings(
        xy_cell=xy_cell,
        yaw_bins=yaw_bins,
        xy_tolerance=plan_tolerance,
        yaw_tolerance=yaw_tolerance,
        cost=cost,  # type: ignore[arg-type]
        turn_penalty=turn_penalty,
        heuristic=heuristic,  # type: ignore[arg-type]
        heuristic_cell=heuristic_cell,
        heuristic_weight=heuristic_weight,
        escalate_after=escalate_after,
        escalated_weight=escalated_weight,
        max_expansions=max_expansions,
        time_limit=search_time_limit,
    )
    with task("planning (expansions)", total=None) as advance:
        result = plan_from_files(
            library,
            goal_xy_yaw,
            start,
            map_file=map_file,
            world=world,
            penalty_file=penalty,
            robot=robot,
            settings=settings,
            resolution=resolution,
            unknown=unknown,  # type: ignore[arg-type]
            on_progress=advance,
        )
    written = write_plan_outputs(result, output, plot, mcap)
    if result.robot.assumed:
        typer.echo(f"note: ROBOT ASSUMED: the library's robot is {result.robot.name}: {result.robot.assumed}", err=True)
    p = result.plan
    x, y, yaw = p.end_pose
    typer.echo(
        f"plan: {len(p.steps)} primitives, {p.length:.2f} m, {p.duration:.1f} s expected, ends at ({x:.2f}, {y:.2f}, "
        f"{yaw:.2f}); {p.expansions} expansions in {p.planning_time * 1e3:.0f} ms -> "
        + ", ".join(str(w) for w in written)
    )
