"""``mplog bench``: benchmarks that print what they measured on this machine."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mplog.cli.app import app

bench_app = typer.Typer(help="Benchmarks: measure speed and memory on this machine.", no_args_is_help=True)
app.add_typer(bench_app, name="bench")

_CLUSTER_SIZES = [500, 1000, 2000, 5000, 10000, 30000, 100000]


@bench_app.command("cluster")
def bench_cluster(
    n: Annotated[list[int] | None, typer.Option("--n", help="Numbers of MPs to cluster (repeat the option).")] = None,
    exact_up_to: Annotated[
        int, typer.Option("--exact-up-to", help="Run exact affinity propagation for N up to this.")
    ] = 5000,
    two_stage_from: Annotated[
        int, typer.Option("--two-stage-from", help="Run two-stage clustering for N from this.")
    ] = 3000,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the generated teleop MPs.")] = 0,
    json_out: Annotated[Path | None, typer.Option("--json", help="Also write the results as JSON here.")] = None,
) -> None:
    """Time and peak memory of clustering N teleop-like MPs, exact and two-stage, one process per run."""
    from dataclasses import asdict

    from rich import box
    from rich.console import Console
    from rich.table import Table

    from mplog.bench.cluster import measure
    from mplog.io.jsonfile import write_document
    from mplog.progress import task

    sizes = sorted(set(n or _CLUSTER_SIZES))
    runs = [(k, "exact") for k in sizes if k <= exact_up_to] + [(k, "two-stage") for k in sizes if k >= two_stage_from]
    results = []
    with task("bench cluster", total=len(runs)) as advance:
        for k, method in runs:
            results.append(measure(k, method, seed))
            advance()
    table = Table(
        title="mplog bench cluster: build_library on generated teleop MPs, one process per run",
        box=box.SIMPLE_HEAD,
        padding=(0, 0, 0, 1),
        pad_edge=False,
    )
    for name in ("N", "method", "groups", "time s", "peak MB", "before MB", "clusters", "mean d", "max d", "conv"):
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
            f"{r.mean_distance:.3f}",
            f"{r.max_distance:.2f}",
            "yes" if r.converged else "NO",
        )
    Console().print(table)
    by = {(r.n, r.method): r for r in results}
    for k in sizes:
        if (k, "exact") in by and (k, "two-stage") in by:
            e, t = by[(k, "exact")], by[(k, "two-stage")]
            change = 100.0 * (t.mean_distance / e.mean_distance - 1.0)
            typer.echo(
                f"N={k}: two-stage mean distance {change:+.1f}% against exact (target within 10%), "
                f"{t.clusters} vs {e.clusters} clusters, {e.seconds / t.seconds:.1f}x faster"
            )
    if json_out is not None:
        write_document(json_out, "bench", 1, {"benchmark": "cluster", "results": [asdict(r) for r in results]})
    largest = max((r for r in results if r.method == "two-stage"), key=lambda r: r.n, default=None)
    if largest is not None:
        typer.echo(
            f"largest two-stage run: {largest.n} MPs in {largest.seconds:.1f} s (target < 60 s), "
            f"peak {largest.peak_mb:.0f} MB (target < 2048 MB)"
        )
