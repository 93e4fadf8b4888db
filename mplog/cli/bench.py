"""``mplog bench ...``: benchmarks that print measured speeds (speed targets live here, not in unit tests).

Every command parses its options, calls its bench in ``mplog.bench`` (one module per benchmark) and prints what
that returns (``Measured``): its lines, then its ``--output`` document, written through ``write_bench``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer

from mplog.cli import options
from mplog.cli.app import app

if TYPE_CHECKING:
    from mplog.bench.record import Measured

bench = typer.Typer(
    help="Benchmarks: run a fixed workload and print what was measured.",
    no_args_is_help=True,
    context_settings={"help_option_names": ["-h", "--help"]},
)
app.add_typer(bench, name="bench")


@bench.callback()
def mark_start() -> None:
    from mplog.bench.record import begin

    begin()


def _show(measured: Measured, output: Path | None) -> None:
    """Print a bench's lines (text, or rich tables), then write its document to ``output`` where one is asked."""
    from mplog.bench.record import write_bench

    for line in measured.lines:
        if isinstance(line, str):
            typer.echo(line)
        else:
            from rich.console import Console

            Console().print(line)
    if output is not None and measured.body is not None:
        write_bench(output, measured.name, measured.version, measured.body)


def _floats(text: str, option: str) -> tuple[float, ...]:
    from mplog.errors import InputError

    try:
        return tuple(float(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise InputError(f"{option} {text!r}: expected comma-separated numbers") from None


def _names(text: str) -> list[str]:
    return [name.strip() for name in text.split(",") if name.strip()]


DURATION = typer.Option(60.0, "--duration", help="Simulated seconds of varied commands per run.")
TIME_STEP = typer.Option(0.002, "--time-step", help="DART time step (s) whose speed is reported.")
COMPARE = typer.Option(
    "0.001,0.002,0.005", "--compare", help="Comma-separated time steps (s) whose trajectories are compared."
)
BENCH_WORLD = typer.Option("lab", "--world", help="World: lab, open, a world .toml file, or 'none' (a bare floor).")


@bench.command("sim")
def bench_sim(
    duration: float = DURATION,
    time_step: float = TIME_STEP,
    compare: str = COMPARE,
    robot: str = options.ROBOT,
    world: str = BENCH_WORLD,
    fault: list[str] = options.FAULT,
    faults_file: Path = options.FAULTS_FILE,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """Real-time factor of the DART simulator, and how much the trajectory depends on the time step."""
    from mplog.bench.sim import sim_bench
    from mplog.robot import Robot
    from mplog.world import World

    steps = _floats(compare, "--compare")
    faults = options.faults_from_options(faults_file, fault)
    bot, place = Robot.load(robot), None if world == "none" else World.load(world)
    _show(sim_bench(bot, place, faults, duration=duration, time_step=time_step, compare_steps=steps), output)


SYNTH_DURATION = typer.Option(60.0, "--duration", help="Simulated seconds of scripted teleop to synthesize.")
SYNTH_AZIMUTH_STEP = typer.Option(0.2, "--azimuth-step", help="Lidar azimuth step in degrees.")
SYNTH_FORMAT = typer.Option("mcap", "--format", help="Bag format to write: mcap, db3 or bag1.")


@bench.command("synth")
def bench_synth(
    duration: float = SYNTH_DURATION,
    world: str = options.WORLD,
    robot: str = options.ROBOT,
    seed: int = options.SEED,
    azimuth_step: float = SYNTH_AZIMUTH_STEP,
    fmt: str = SYNTH_FORMAT,
    fault: list[str] = options.FAULT,
    faults_file: Path = options.FAULTS_FILE,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """Wall time of `mplog synth` against the simulated time, split into DART, teleop, ray casting and writing.

    The bag goes to a temporary folder and is deleted afterwards.
    """
    from mplog.bench.synth import synth_bench
    from mplog.robot import Robot
    from mplog.world import World

    faults = options.faults_from_options(faults_file, fault)
    _show(synth_bench(World.load(world), Robot.load(robot), duration, seed, azimuth_step, fmt, faults), output)


FRICTIONS = typer.Option(
    "0.3,0.5,0.6,0.8,1.0,1.2", "--frictions", help="Comma-separated ground-wheel friction coefficients to try."
)
PAYLOAD = typer.Option(10.0, "--payload-kg", help="Payload (kg, at base_link) for the loaded columns.")
HEADINGS = typer.Option(
    "0,15,30,37,45,60,75,90", "--headings", help="Comma-separated headings (degrees) of the turn-on-the-spot sweep."
)


@bench.command("friction")
def bench_friction(
    frictions: str = FRICTIONS,
    payload_kg: float = PAYLOAD,
    robot: str = options.ROBOT,
    fault: list[str] = options.FAULT,
    faults_file: Path = options.FAULTS_FILE,
    headings: str = HEADINGS,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """How friction changes an in-place turn and a start from rest, healthy and loaded (the nominal's evidence),
    and how the turn's rate depends on the heading (it should not: the floor has no preferred direction)."""
    from mplog.bench.sim import friction_bench
    from mplog.robot import Robot

    mus, angles = _floats(frictions, "--frictions"), _floats(headings, "--headings")
    faults = options.faults_from_options(faults_file, fault)
    _show(friction_bench(Robot.load(robot), mus, payload_kg, faults, angles), output)


CLUSTER_SIZES = typer.Option(
    None, "--n", help="Numbers of MPs to cluster, repeatable [default: 500 1000 2000 5000 10000 30000 100000]."
)
CLUSTER_EXACT_UP_TO = typer.Option(5000, "--exact-up-to", help="Run exact affinity propagation for N up to this.")
CLUSTER_TWO_STAGE_FROM = typer.Option(3000, "--two-stage-from", help="Run two-stage clustering for N from this.")


@bench.command("cluster")
def bench_cluster(
    n: list[int] = CLUSTER_SIZES,
    exact_up_to: int = CLUSTER_EXACT_UP_TO,
    two_stage_from: int = CLUSTER_TWO_STAGE_FROM,
    seed: int = options.SEED,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """Time and peak memory of clustering N teleop-like MPs, exact and two-stage, one process per run."""
    from mplog.bench.cluster import cluster_bench

    _show(cluster_bench(n or [], exact_up_to, two_stage_from, seed), output)


PLAN_PAIRS = typer.Option(50, "--pairs", help="Seeded random start/goal pairs per map.")
PLAN_CHECKED = typer.Option(10, "--checked", help="Pairs per short/cross workload also planned with weight 1.")
PLAN_MEMORY_PAIRS = typer.Option(
    10, "--memory-pairs", help="Pairs per large map planned again in a fresh process to measure its memory (0: none)."
)
PLAN_CHECKED_LARGE = typer.Option(
    3, "--checked-large", help="Pairs per large workload also planned with weight 1 (seconds each, in a child process)."
)
PLAN_PEERS = typer.Option(False, "--peers", help="Also plan the first --peer-pairs pairs per map with OMPL.")
PLAN_PEER_PAIRS = typer.Option(10, "--peer-pairs", help="Pairs per map OMPL plans (each takes about 1.5 s).")
PLAN_LARGE_PAIRS = typer.Option(50, "--large-pairs", help="Pairs on the 50 m and warehouse maps.")
PLAN_MAX_EXPANSIONS = typer.Option(
    200_000, "--max-expansions", help="Expansions per plan before it counts as failed (not wall time: the load varies)."
)
PLAN_SWEEP = typer.Option(
    False, "--sweep", help="Also time heuristic weights 1/1.05 x cells 0.1/0.15/0.2 m x 36/72 bins on 10 pairs."
)
PLAN_MARKDOWN = typer.Option(None, "--markdown", help="Also write the tables as Markdown (for the manual).")
PLAN_LIBRARY = typer.Option(
    None, "--library", help="Use this library (mplog.library or mplog.primitives) as the learned one."
)


@bench.command("plan")
def bench_plan(
    pairs: int = PLAN_PAIRS,
    checked: int = PLAN_CHECKED,
    checked_large: int = PLAN_CHECKED_LARGE,
    memory_pairs: int = PLAN_MEMORY_PAIRS,
    peers: bool = PLAN_PEERS,
    peer_pairs: int = PLAN_PEER_PAIRS,
    large_pairs: int = PLAN_LARGE_PAIRS,
    max_expansions: int = PLAN_MAX_EXPANSIONS,
    sweep: bool = PLAN_SWEEP,
    robot: str = options.ROBOT,
    output: Path = options.BENCH_OUTPUT,
    markdown: Path = PLAN_MARKDOWN,
    library: Path = PLAN_LIBRARY,
) -> None:
    """Motion-primitive A* over random start/goal pairs on lab, open, a 50 m strewn map and a warehouse."""
    from mplog.bench.plan import plan_bench
    from mplog.robot import Robot

    measured = plan_bench(
        Robot.load(robot), library, pairs=pairs, large_pairs=large_pairs, checked=checked,
        checked_large=checked_large, memory_pairs=memory_pairs, peers=peers, peer_pairs=peer_pairs,
        max_expansions=max_expansions, sweep=sweep, markdown=markdown,
    )  # fmt: skip
    _show(measured, output)


PAGE_REPORTS = typer.Option(
    Path("reports/bench"), "--reports", help="Folder of benchmark outputs (<command>.json, from --output)."
)
PAGE_OUTPUT = typer.Option(Path("docs/benchmarks.md"), "--output", "-o", help="The Markdown page to write.")


@bench.command("page")
def bench_page(reports: Path = PAGE_REPORTS, output: Path = PAGE_OUTPUT) -> None:
    """Write the manual's benchmarks page from the recorded benchmark outputs (a row says where one is missing)."""
    from mplog.bench.page import write_page

    typer.echo(write_page(reports, output))


LIBRARY = typer.Option(
    None, "--library", help="Library to navigate with (mplog.library); default the designed library of the robot."
)
NO_ADAPT = typer.Option(False, "--no-adapt", help="Replan after every primitive but never vote (for comparison).")


@bench.command("navigate")
def bench_navigate(
    library: Path = LIBRARY,
    world: str = options.WORLD,
    robot: str = options.ROBOT,
    time_limit: float = options.TIME_LIMIT,
    no_adapt: bool = NO_ADAPT,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """Adaptive navigation to (3, 2) and (3, -2), healthy and under the paper's caps: speed and replanning time."""
    from mplog.bench.navigate import library_or_designed, navigate_bench
    from mplog.robot import Robot
    from mplog.world import World

    lib, name = library_or_designed(library, Robot.load(robot)), str(library or "designed")
    _show(navigate_bench(lib, name, World.load(world), time_limit, adapt=not no_adapt), output)


HEALTHY_LIBRARY = typer.Option(..., "--library", help="A library learned on a healthy robot (mplog.library).")
WORLDS = typer.Option("lab,open", "--worlds", help="Comma-separated worlds to plan in.")
PAIRS = typer.Option(30, "--pairs", help="Random start/goal pairs per world.")
PAIRS_SEED = typer.Option(1, "--seed", help="Seed of the random start/goal pairs.")


@bench.command("consistency")
def bench_consistency(
    library: Path = HEALTHY_LIBRARY,
    worlds: str = WORLDS,
    pairs: int = PAIRS,
    seed: int = PAIRS_SEED,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """The healthy robot's end-pose errors replaying a healthy library's plans: where the CCDMP thresholds come from."""
    from mplog.bench.consistency import consistency_bench
    from mplog.primitives.library import Library

    _show(consistency_bench(Library.load(library), str(library), worlds, pairs, seed), output)


ADAPT_N = typer.Option(10, "--n", help="Scenarios per fault family (each driven by every arm).")
ADAPT_ARMS = typer.Option(
    "adapt,no-adapt,paper,kept,predict", "--arms", help="Comma-separated arms: adapt, no-adapt, paper, kept, predict."
)
ADAPT_FAMILIES = typer.Option("one side 2-3,compound", "--families", help="Comma-separated fault families.")


@bench.command("adapt")
def bench_adapt(
    library: Path = LIBRARY,
    robot: str = options.ROBOT,
    n: int = ADAPT_N,
    seed: int = options.SEED,
    arms: str = ADAPT_ARMS,
    families: str = ADAPT_FAMILIES,
    jobs: int = options.JOBS,
    output: Path | None = options.BENCH_OUTPUT,
) -> None:
    """Every arm on the same seeded doorway scenarios: successes (no collision), Wilson 95%, paired with no-adapt."""
    from mplog.bench.adapt import adapt_bench
    from mplog.bench.navigate import library_or_designed
    from mplog.bench.record import write_bench
    from mplog.robot import Robot

    lib, name = library_or_designed(library, Robot.load(robot)), str(library or "designed")
    save = (lambda body: write_bench(output, "adapt", 1, body)) if output is not None else None
    _show(adapt_bench(lib, name, n, seed, _names(arms), _names(families), jobs, save), None)


@bench.command("dwa")
def bench_dwa(
    world: str = options.WORLD,
    robot: str = options.ROBOT,
    time_limit: float = options.TIME_LIMIT,
    localization: str = options.LOCALIZATION,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """The DWA baseline to (3, 2) and (3, -2), healthy and under the paper's caps: real-time factor and cycle time."""
    from mplog.bench.baseline import dwa_bench
    from mplog.robot import Robot
    from mplog.world import World

    where = options.localization_for(localization, "wheel-odometry")
    _show(dwa_bench(World.load(world), Robot.load(robot), time_limit, where), output)  # type: ignore[arg-type]


EXTRACT_BAG = typer.Option(None, "--bag", help="Bag to extract (default: synthesize the lab log, delete it after).")
EXTRACT_DURATION = typer.Option(200.0, "--duration", help="Seconds of the synthesized lab log.")


@bench.command("extract")
def bench_extract(
    bag: Path | None = EXTRACT_BAG,
    duration: float = EXTRACT_DURATION,
    seed: int = options.SEED,
    world: str = options.WORLD,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """Wall time of `mplog extract` against bare KISS-ICP register_frame over the same decoded scans."""
    from mplog.bench.extract import extract_bench

    _show(extract_bench(bag, duration, seed, world), output)


FLEET_LOGS = typer.Argument(
    None, help="A fleet (folders FLEET/ROBOT/..., bags or a manifest CSV); default: synthesize one."
)
FLEET_ROBOTS = typer.Option(4, "--robots", help="Robots of the synthesized fleet.")
FLEET_DAYS = typer.Option(5, "--days", help="Days (logs per robot) of the synthesized fleet.")
FLEET_DURATION = typer.Option(6.0, "--duration", help="Seconds per synthesized log.")
FLEET_AZIMUTH_STEP = typer.Option(2.0, "--azimuth-step", help="Lidar azimuth step (degrees) of the synthesized logs.")
FLEET_WORKERS = typer.Option(
    2, "--workers", help="Worker processes of the largest local cluster timed (1 is timed too)."
)
FLEET_REPEATS = typer.Option(1, "--repeats", help="Times each way is run (medians are reported).")
FLEET_BOOTSTRAP = typer.Option(50, "--bootstrap", help="Bootstrap refits behind each estimate.")


@bench.command("fleet")
def bench_fleet(
    logs: list[Path] | None = FLEET_LOGS,
    robots: int = FLEET_ROBOTS,
    days: int = FLEET_DAYS,
    duration: float = FLEET_DURATION,
    azimuth_step: float = FLEET_AZIMUTH_STEP,
    workers: int = FLEET_WORKERS,
    repeats: int = FLEET_REPEATS,
    bootstrap: int = FLEET_BOOTSTRAP,
    seed: int = options.SEED,
    output: Path | None = options.BENCH_OUTPUT,
) -> None:
    """Extract the same logs with a plain loop and with mplog fleet extract on 1 and --workers workers: wall time, task
    CPU, the speed-up over 1 worker and the engine's overhead over the loop. Wall times depend on the load."""
    from mplog.bench.fleet import SynthesizedFleet, fleet_bench
    from mplog.fleet.store import FleetSettings

    synthesized = SynthesizedFleet(robots, days, duration, azimuth_step)
    settings = FleetSettings(bootstrap=bootstrap, seed=seed)
    _show(fleet_bench(logs, synthesized, workers, repeats, settings, echo=typer.echo), output)


FUZZ_CASES = typer.Option(10, "--cases", help="Damaged copies of each source bag.")
FUZZ_TIMEOUT = typer.Option(120.0, "--timeout", help="Seconds a case may run before it counts as a hang.")
FUZZ_REALDATA = typer.Option(
    None, "--realdata", help="A folder of real recordings to damage too (read, never written)."
)
FUZZ_EXTRACT = typer.Option(True, "--extract/--no-extract", help="Also run mplog extract on each case.")


@bench.command("fuzz")
def bench_fuzz(
    cases: int = FUZZ_CASES,
    timeout: float = FUZZ_TIMEOUT,
    realdata: Path | None = FUZZ_REALDATA,
    extract: bool = FUZZ_EXTRACT,
    output: Path | None = options.BENCH_OUTPUT,
    seed: int = options.SEED,
) -> None:
    """Counts of success, one-line error, traceback, hang and changed input, per storage and command."""
    from mplog.bench.fuzz import fuzz_bench

    _show(fuzz_bench(cases, timeout, realdata, extract, seed, echo=typer.echo), output)


BATCH_SIZE = typer.Option(2000, "--batch-size", help="Sampled trajectories per MPPI cycle (Nav2's 2000).")
STOP_TOLERANCE = typer.Option(
    0.25, "--stop-tolerance", help="The goal checker's xy_goal_tolerance (m); success is judged within 0.25 m."
)


@bench.command("mppi")
def bench_mppi(
    world: str = options.WORLD,
    robot: str = options.ROBOT,
    time_limit: float = options.TIME_LIMIT,
    localization: str = options.LOCALIZATION,
    batch_size: int = BATCH_SIZE,
    stop_tolerance: float = STOP_TOLERANCE,
    output: Path = options.BENCH_OUTPUT,
) -> None:
    """Nav2 with MPPI to (3, 2) and (3, -2), healthy and under the paper's caps: cycle time and real-time factor."""
    from mplog.bench.baseline import mppi_bench
    from mplog.robot import Robot
    from mplog.world import World

    where = options.localization_for(localization, "wheel-odometry")
    measured = mppi_bench(World.load(world), Robot.load(robot), time_limit, where, batch_size, stop_tolerance)  # type: ignore[arg-type]
    _show(measured, output)


PLANAR_DURATION = typer.Option(60.0, "--duration", help="Seconds of the synthesized lab log.")
PLANAR_AZIMUTH_STEP = typer.Option(
    0.4, "--azimuth-step", help="Lidar azimuth step in degrees (the planar lidar's too)."
)


@bench.command("planar")
def bench_planar(
    duration: float = PLANAR_DURATION,
    azimuth_step: float = PLANAR_AZIMUTH_STEP,
    world: str = options.WORLD,
    seed: int = options.SEED,
    output: Path | None = options.BENCH_OUTPUT,
) -> None:
    """ATE and motion-primitive path error of KISS-ICP on the VLP-16 and on a planar lidar (its +1 degree
    laser as a LaserScan) over the same drive, both against the simulator's ground truth."""
    from mplog.bench.planar import planar_bench

    _show(planar_bench(world, duration, azimuth_step, seed), output)


REPORT_WORKDIR = typer.Option(
    Path("bench-report"), "--workdir", help="Folder for the synthesized bags and their extractions."
)
REPORT_DURATION = typer.Option(200.0, "--duration", help="Simulated seconds of teleop per log.")
REPORT_AZIMUTH_STEP = typer.Option(
    0.4, "--azimuth-step", help="Lidar azimuth step in degrees (coarser is faster to synthesize)."
)
REPORT_HEALTHY = typer.Option(
    0, "--healthy", help="More healthy logs, for the spread of the estimates over healthy seeds."
)
REPORT_KEEP_BAGS = typer.Option(False, "--keep-bags", help="Keep the bags (about 3 MB a second of log).")
REPORT_REUSE = typer.Option(
    False, "--reuse", help="Reuse the extractions a previous run with the same settings left in --workdir."
)
REPORT_OUTPUT = typer.Option(None, "--output", help="Also write the results as versioned JSON (mplog.bench_report).")


@bench.command("report")
def bench_report(
    workdir: Path = REPORT_WORKDIR,
    duration: float = REPORT_DURATION,
    azimuth_step: float = REPORT_AZIMUTH_STEP,
    healthy: int = REPORT_HEALTHY,
    keep_bags: bool = REPORT_KEEP_BAGS,
    reuse: bool = REPORT_REUSE,
    robot: str = options.ROBOT,
    world: str = options.WORLD,
    seed: int = options.SEED,
    output: Path | None = REPORT_OUTPUT,
) -> None:
    """Synthesize a healthy reference and one log per fault, report on each, and print estimate against truth."""
    from mplog.bench.report import report_bench
    from mplog.robot import Robot
    from mplog.world import World

    measured = report_bench(
        workdir, Robot.load(robot), World.load(world), duration=duration, seed=seed, azimuth_step=azimuth_step,
        healthy=healthy, keep_bags=keep_bags, reuse=reuse,
    )  # fmt: skip
    _show(measured, output)


VERDICT_WORKDIR = typer.Option(
    Path("bench-verdict"), "--workdir", help="Folder that caches each log's estimates (a rerun judges them again)."
)
VERDICT_DURATIONS = typer.Option("20,60,200", "--durations", help="Comma-separated log lengths (s).")
VERDICT_COUNT = typer.Option(20, "--count", help="Healthy logs, and faulty logs, per length.")
VERDICT_BOOTSTRAP = typer.Option(200, "--bootstrap", help="Bootstrap refits behind each interval.")


@bench.command("verdict")
def bench_verdict(
    workdir: Path = VERDICT_WORKDIR,
    durations: str = VERDICT_DURATIONS,
    count: int = VERDICT_COUNT,
    bootstrap: int = VERDICT_BOOTSTRAP,
    robot: str = options.ROBOT,
    world: str = options.WORLD,
    output: Path | None = options.BENCH_OUTPUT,
) -> None:
    """Judge seeded healthy and faulty logs of each length; print how often the verdict is right, wrong or unsure."""
    from mplog.bench.verdict import verdict_bench
    from mplog.robot import Robot
    from mplog.world import World

    lengths = _floats(durations, "--durations")
    _show(verdict_bench(workdir, Robot.load(robot), World.load(world), lengths, count, bootstrap), output)


REALDATA = Path(__file__).resolve().parents[2].parent / "shared" / "realdata"
"""Recordings of real robots beside the checkout, where they are."""
REAL_FOLDER = typer.Option(
    None, "--folder", help="A folder of recordings (bags, rosbag2 folders; default: ../shared/realdata)."
)


@bench.command("real")
def bench_real(
    folder: Path | None = REAL_FOLDER,
    output: Path | None = options.BENCH_OUTPUT,
) -> None:
    """Per recording with a lidar and wheel odometry: the lidar alone and fused against the odometry (path, turning,
    ATE), scans used, primitives per 10 s of motion, wall time; and every planar scan matcher compared."""
    from mplog.bench.real import real_bench
    from mplog.errors import InputError

    where = folder if folder is not None else REALDATA
    if not where.is_dir():
        raise InputError(f"{where}: no such folder of recordings; name one with --folder")
    _show(real_bench(where), output)
