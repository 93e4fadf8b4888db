"""``mplog bench ...``: benchmarks that print measured speeds (speed targets live here, not in unit tests)."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import typer

from mplog.cli import options
from mplog.cli.app import app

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
    from mplog.bench.record import write_bench
    from mplog.bench.sim import SIM_TARGET_RTF, benchmark_sim
    from mplog.robot import Robot
    from mplog.world import World

    steps = _floats(compare, "--compare")
    faults = options.faults_from_options(faults_file, fault)
    result = benchmark_sim(
        Robot.load(robot),
        None if world == "none" else World.load(world),
        faults,
        duration=duration,
        time_step=time_step,
        compare_steps=steps,
    )
    main = result.main
    verdict = "met" if main.cpu_real_time_factor >= SIM_TARGET_RTF else "MISSED"
    for run in result.runs:
        typer.echo(
            f"time step {run.time_step * 1e3:g} ms: {run.real_time_factor:.1f}x real time "
            f"({run.cpu_real_time_factor:.1f}x by CPU time); vs "
            f"{result.reference_step * 1e3:g} ms: max position difference {run.max_position_diff * 100:.2f} cm, "
            f"at the end {run.final_position_diff * 100:.2f} cm, max yaw difference {run.max_yaw_diff:.4f} rad"
        )
    if output is not None:
        write_bench(output, "sim", 1, {"faults": faults.to_dict(), **asdict(result)})
    typer.echo(
        f"DART sim: {result.duration:g} s simulated in {main.wall_seconds:.2f} s at a {time_step * 1e3:g} ms step = "
        f"{main.real_time_factor:.1f}x real time by the wall clock, {main.cpu_real_time_factor:.1f}x by CPU time "
        f"(target {SIM_TARGET_RTF:g}x by CPU time: {verdict}); "
        f"path {result.path_length:.1f} m, {'collided' if result.collided else 'no collision'}, "
        f"faults: {faults.describe()}"
    )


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
    import tempfile

    from mplog.bench.record import write_bench
    from mplog.bench.synth import SYNTH_TARGET_RTF
    from mplog.io.bag_writer import BAG_FORMATS, bag_format_for
    from mplog.progress import task
    from mplog.robot import Robot
    from mplog.sim.lidar import Vlp16
    from mplog.sim.synth import SynthSettings, synthesize
    from mplog.world import World

    fmt = bag_format_for(f"bench{BAG_FORMATS.get(fmt, '')}", fmt)
    settings = SynthSettings(
        world=World.load(world),
        robot=Robot.load(robot),
        duration=duration,
        seed=seed,
        faults=options.faults_from_options(faults_file, fault),
        lidar=Vlp16(azimuth_step_deg=azimuth_step),
    )
    with (
        tempfile.TemporaryDirectory(prefix="mplog-bench-synth-") as folder,
        task("bench synth (simulated s)", total=settings.duration, unit="s") as advance,
    ):
        s = synthesize(settings, Path(folder) / f"bench{BAG_FORMATS[fmt]}", fmt, on_progress=advance)
    split = {"DART": s.timings["sim"], "teleop": s.timings["driver"], "ray casting": s.timings["lidar"]}
    split["messages + writing"] = s.timings["write"]
    split["other"] = s.wall_time - sum(split.values())
    scans = s.counts["/velodyne_points"]
    if output is not None:
        write_bench(output, "synth", 1, {"settings": settings.truth(), "summary": asdict(s), "split": split})
    verdict = "met" if s.real_time_factor > SYNTH_TARGET_RTF else "MISSED"
    parts = ", ".join(f"{name} {seconds:.2f} s" for name, seconds in split.items())
    typer.echo(
        f"synth: {s.duration:g} s simulated in {s.wall_time:.1f} s = {s.real_time_factor:.2f}x real time "
        f"(target > {SYNTH_TARGET_RTF:g}x: {verdict}); DART alone {s.duration / s.timings['sim']:.0f}x real time; "
        f"split: {parts}; per scan {1e3 * s.timings['lidar'] / scans:.1f} ms ray casting, "
        f"{1e3 * s.timings['write'] / scans:.1f} ms writing; bag {s.size_bytes / 1e6:.0f} MB ({s.format})"
    )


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
    from mplog.bench.record import write_bench
    from mplog.bench.sim import HEADING_SPREAD_TARGET, friction_sweep, heading_sweep
    from mplog.robot import Robot

    mus = _floats(frictions, "--frictions")
    angles = _floats(headings, "--headings")
    bot, faults = Robot.load(robot), options.faults_from_options(faults_file, fault)
    rows = friction_sweep(bot, mus, payload_kg, faults)
    loaded = f"+{payload_kg:g} kg"
    typer.echo(f"{'friction':>8} {'yaw ratio':>9} {loaded:>9} {'accel m/s2':>10} {loaded:>9}")
    for r in rows:
        typer.echo(
            f"{r.friction:8.2f} {r.yaw_ratio:9.3f} {r.yaw_ratio_payload:9.3f} "
            f"{r.acceleration:10.2f} {r.acceleration_payload:9.2f}"
        )
    typer.echo(f"friction sweep: {len(rows)} coefficients, in-place turn at 1 rad/s for 3 s, start to 1 m/s")
    ratios = heading_sweep(bot, angles, faults)
    mean = sum(ratios) / len(ratios)
    typer.echo(f"{'heading':>8} {'yaw ratio':>9} {'vs mean':>8}")
    for angle, ratio in zip(angles, ratios, strict=True):
        typer.echo(f"{angle:7g}° {ratio:9.4f} {100.0 * (ratio / mean - 1.0):+7.2f}%")
    spread = (max(ratios) - min(ratios)) / mean
    verdict = "met" if spread <= HEADING_SPREAD_TARGET else "MISSED"
    typer.echo(
        f"heading sweep: steady turn on the spot at 1 rad/s, friction {faults.friction:g}; "
        f"spread {100 * spread:.2f}% of the mean {mean:.4f} (target <= {100 * HEADING_SPREAD_TARGET:g}%: {verdict})"
    )
    if output is not None:
        body = {"payload_kg": payload_kg, "faults": faults.to_dict(), "frictions": [asdict(r) for r in rows]}
        write_bench(output, "friction", 1, {**body, "headings": list(angles), "yaw_ratios": ratios})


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
    from rich import box
    from rich.console import Console
    from rich.table import Table

    from mplog.bench.cluster import TARGET_LOSS, TARGET_PEAK_MB, TARGET_SECONDS, measure
    from mplog.bench.record import write_bench
    from mplog.progress import task

    sizes = sorted(set(n or [500, 1000, 2000, 5000, 10000, 30000, 100000]))
    runs = [(k, "exact") for k in sizes if k <= exact_up_to] + [(k, "two-stage") for k in sizes if k >= two_stage_from]
    results = []
    with task("bench cluster", total=len(runs)) as advance:
        for k, method in runs:
            results.append(measure(k, method, seed))
            advance()
    table = Table(
        title="build_library on generated teleop MPs, one process per run",
        box=box.SIMPLE_HEAD,
        padding=(0, 0, 0, 1),
        pad_edge=False,
    )
    for name in ("N", "method", "groups", "time s", "peak MB", "pre MB", "clusters", "AP it", "mean d", "max d"):
        table.add_column(name, justify="right")
    for r in results:
        table.add_row(
            str(r.n),
            r.method,
            str(r.preclusters or "-"),
            f"{r.seconds:.2f}",
            f"{r.peak_mb:.0f}",
            f"{r.baseline_mb:.0f}",
            str(r.clusters),
            f"{r.iterations}" + ("" if r.converged else "*"),
            f"{r.mean_distance:.3f}",
            f"{r.max_distance:.2f}",
        )
    Console().print(table)
    typer.echo(
        "pre MB: peak memory before clustering (Python, imports, the MPs); mean d / max d: feature distance of "
        "MPs to their exemplar; * affinity propagation did not converge"
    )
    if output is not None:
        write_bench(output, "cluster", 1, {"seed": seed, "results": [asdict(r) for r in results]})
    by = {(r.n, r.method): r for r in results}
    for k in sizes:
        if (k, "exact") in by and (k, "two-stage") in by:
            e, t = by[(k, "exact")], by[(k, "two-stage")]
            change = t.mean_distance / e.mean_distance - 1.0
            verdict = "met" if abs(change) <= TARGET_LOSS else "MISSED"
            typer.echo(
                f"N={k}: two-stage mean distance {100 * change:+.1f}% against exact (target within "
                f"{100 * TARGET_LOSS:g}%: {verdict}); {t.clusters} vs {e.clusters} clusters; "
                f"{t.seconds:.1f} s vs {e.seconds:.1f} s; peak {t.peak_mb:.0f} MB vs {e.peak_mb:.0f} MB"
            )
    largest = max(results, key=lambda r: (r.n, r.method == "two-stage"))
    fast = largest.seconds < TARGET_SECONDS
    small = largest.peak_mb < TARGET_PEAK_MB
    typer.echo(
        f"bench cluster: largest run {largest.n} MPs ({largest.method}) in {largest.seconds:.1f} s "
        f"(target < {TARGET_SECONDS:g} s: {'met' if fast else 'MISSED'}), peak {largest.peak_mb:.0f} MB "
        f"(target < {TARGET_PEAK_MB:g} MB: {'met' if small else 'MISSED'}), {largest.clusters} clusters"
    )


def _floats(text: str, option: str) -> tuple[float, ...]:
    from mplog.errors import InputError

    try:
        return tuple(float(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise InputError(f"{option} {text!r}: expected comma-separated numbers") from None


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
    from mplog.bench.plan import DOCUMENT_VERSION, benchmark_plan, report_lines
    from mplog.bench.record import write_bench
    from mplog.planning.astar import PlannerSettings
    from mplog.planning.pipeline import load_motions
    from mplog.progress import task
    from mplog.robot import Robot

    loaded = load_motions(library)[0] if library is not None else None
    name = f"{library.name} ({len(loaded)} enabled primitives)" if loaded is not None else ""
    settings = PlannerSettings(max_expansions=max_expansions, time_limit=3600.0)
    with task("bench plan", total=14 + (12 if sweep else 0)) as advance:
        result = benchmark_plan(
            Robot.load(robot), pairs, large_pairs, settings, sweep=sweep, advance=advance, library=loaded,
            library_name=name, checked=checked, checked_large=checked_large, memory_pairs=memory_pairs,
            peers=peers, peer_pairs=peer_pairs,
        )  # fmt: skip
    lines = report_lines(result)
    for line in lines:
        typer.echo(line)
    if result.discretisation:
        typer.echo(f"settings sweep over {result.discretisation[0]['pairs']} start/goal pairs in lab and open")
        for row in result.discretisation:
            typer.echo(
                f"weight {row['heuristic_weight']:.2f}, cell {row['xy_cell']:.2f} m, {row['yaw_bins']:>2} bins: "
                f"median {row['median_cpu_ms']:6.1f} ms (max {row['max_cpu_ms']:6.1f}), "
                f"{row['median_expansions']:6.0f} expansions, cost +{100 * row['mean_cost_excess']:.2f}% on average "
                f"(+{100 * row['max_cost_excess']:.2f}% at most) over the best"
            )
    if output is not None:
        write_bench(output, "plan", DOCUMENT_VERSION, asdict(result))
    if markdown is not None:
        markdown.write_text("\n".join(lines) + "\n")


PAGE_REPORTS = typer.Option(
    Path("reports/bench"), "--reports", help="Folder of benchmark outputs (<command>.json, from --output)."
)
PAGE_OUTPUT = typer.Option(Path("docs/benchmarks.md"), "--output", "-o", help="The Markdown page to write.")


@bench.command("page")
def bench_page(reports: Path = PAGE_REPORTS, output: Path = PAGE_OUTPUT) -> None:
    """Write the manual's benchmarks page from the recorded benchmark outputs (a row says where one is missing)."""
    from mplog.bench.page import BENCHES, read_reports, render
    from mplog.io.atomic import write_text

    text = render(reports)
    recorded = read_reports(reports)
    missing = [b.name for b in BENCHES if b.name not in recorded]
    write_text(output, text)
    typer.echo(
        f"wrote {output}: {len(BENCHES)} benchmarks, {len(recorded)} recorded"
        + (f", not recorded: {', '.join(missing)}" if missing else "")
    )
