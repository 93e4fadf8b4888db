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

SIM_TARGET_RTF = 50.0
"""Issue 2: the DART part alone runs at least 50 times faster than real time."""


DURATION = typer.Option(60.0, "--duration", help="Simulated seconds of varied commands per run.")
TIME_STEP = typer.Option(0.002, "--time-step", help="DART time step (s) whose speed is reported.")
COMPARE = typer.Option(
    "0.001,0.002,0.005", "--compare", help="Comma-separated time steps (s) whose trajectories are compared."
)
BENCH_WORLD = typer.Option("lab", "--world", help="World: lab, open, a world .toml file, or 'none' (a bare floor).")
OUTPUT = typer.Option(None, "--output", help="Also write the figures as versioned JSON (mplog.bench_sim).")


@bench.command("sim")
def bench_sim(
    duration: float = DURATION,
    time_step: float = TIME_STEP,
    compare: str = COMPARE,
    robot: str = options.ROBOT,
    world: str = BENCH_WORLD,
    fault: list[str] = options.FAULT,
    faults_file: Path = options.FAULTS_FILE,
    output: Path = OUTPUT,
) -> None:
    """Real-time factor of the DART simulator, and how much the trajectory depends on the time step."""
    from mplog.errors import InputError
    from mplog.io.jsonfile import write_document
    from mplog.robot import Robot
    from mplog.sim.dart_bench import benchmark_sim
    from mplog.world import World

    try:
        steps = tuple(float(s) for s in compare.split(",") if s.strip())
    except ValueError:
        raise InputError(f"--compare {compare!r}: expected comma-separated time steps in seconds") from None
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
    verdict = "met" if main.real_time_factor >= SIM_TARGET_RTF else "MISSED"
    for run in result.runs:
        typer.echo(
            f"time step {run.time_step * 1e3:g} ms: {run.real_time_factor:.1f}x real time; vs "
            f"{result.reference_step * 1e3:g} ms: max position difference {run.max_position_diff * 100:.2f} cm, "
            f"at the end {run.final_position_diff * 100:.2f} cm, max yaw difference {run.max_yaw_diff:.4f} rad"
        )
    if output is not None:
        write_document(output, "bench_sim", 1, {"faults": faults.to_dict(), **asdict(result)})
    typer.echo(
        f"DART sim: {result.duration:g} s simulated in {main.wall_seconds:.2f} s at a {time_step * 1e3:g} ms step = "
        f"{main.real_time_factor:.1f}x real time (target {SIM_TARGET_RTF:g}x: {verdict}); "
        f"path {result.path_length:.1f} m, {'collided' if result.collided else 'no collision'}, "
        f"faults: {faults.describe()}"
    )
