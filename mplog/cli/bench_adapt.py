"""``mplog bench adapt``: does adaptation help? Arms of the adaptive navigator on tight doorway layouts under
severe and compound faults, with Wilson intervals and paired comparisons against no adaptation."""

from __future__ import annotations

from pathlib import Path

import typer

from mplog.cli import options
from mplog.cli.bench import bench
from mplog.cli.bench_navigate import LIBRARY, _library
from mplog.cli.experiment import JOBS

N = typer.Option(10, "--n", help="Scenarios per fault family (each driven by every arm).")
ARMS = typer.Option(
    "adapt,no-adapt,paper,kept,predict", "--arms", help="Comma-separated arms: adapt, no-adapt, paper, kept, predict."
)
FAMILIES = typer.Option("one side 2-3,compound", "--families", help="Comma-separated fault families.")


@bench.command("adapt")
def bench_adapt(
    library: Path = LIBRARY,
    robot: str = options.ROBOT,
    n: int = N,
    seed: int = options.SEED,
    arms: str = ARMS,
    families: str = FAMILIES,
    jobs: int = JOBS,
    output: Path | None = options.BENCH_OUTPUT,
) -> None:
    """Every arm on the same seeded doorway scenarios: successes (no collision), Wilson 95%, paired with no-adapt."""
    from dataclasses import asdict

    from mplog.bench.adapt import compare_arms, draw_scenarios, summarize
    from mplog.bench.record import write_bench
    from mplog.progress import task

    lib = _library(library, robot)
    arm_list = [a.strip() for a in arms.split(",") if a.strip()]
    scenarios = draw_scenarios(n, seed, [f.strip() for f in families.split(",") if f.strip()])
    runs = len(scenarios) * len(arm_list)

    shown = [0]

    def write(outcomes: list) -> None:  # after every finished job, so a long run shows what it has
        advance(len(outcomes) - shown[0])
        shown[0] = len(outcomes)
        if output is not None:
            body = {"n": n, "seed": seed, "arms": arm_list, "runs": [asdict(o) for o in outcomes]}
            write_bench(output, "adapt", 1, {**body, "summary": [asdict(r) for r in summarize(outcomes)]})

    with task("bench adapt (runs)", total=runs) as advance:
        outcomes = compare_arms(lib, scenarios, arm_list, jobs, on_done=write)
    typer.echo(f"library: {library or 'designed'}; {n} doorway scenarios per family, seed {seed}; ground truth")
    typer.echo("family         arm        success  Wilson 95%     vs no-adapt: wins losses  McNemar p  collisions")
    for r in summarize(outcomes):
        typer.echo(
            f"{r.family:13s}  {r.arm:9s}  {r.successes:3d}/{r.runs:<3d}  {r.interval[0]:.2f}-{r.interval[1]:.2f}"
            f"      {r.wins:4d} {r.losses:6d}  {r.p_value:9.3f}  {r.collisions:10d}"
        )
