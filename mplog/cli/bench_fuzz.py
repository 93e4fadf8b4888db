"""``mplog bench fuzz``: damaged bags of every storage through ``mplog info`` and ``mplog extract``."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Annotated

import typer

from mplog.cli import options
from mplog.cli.bench import bench


@bench.command("fuzz")
def bench_fuzz(
    cases: Annotated[int, typer.Option("--cases", help="Damaged copies of each source bag.")] = 10,
    timeout: Annotated[
        float, typer.Option("--timeout", help="Seconds a case may run before it counts as a hang.")
    ] = 120.0,
    realdata: Annotated[
        Path | None, typer.Option("--realdata", help="A folder of real recordings to damage too (read, never written).")
    ] = None,
    extract: Annotated[
        bool, typer.Option("--extract/--no-extract", help="Also run mplog extract on each case.")
    ] = True,
    output: Path | None = options.BENCH_OUTPUT,
    seed: int = options.SEED,
) -> None:
    """Counts of success, one-line error, traceback, hang and changed input, per storage and command."""
    from mplog.bench.fuzz import OUTCOMES, make_cases, real_sources, run_case, synthesized_sources, tally
    from mplog.bench.record import write_bench
    from mplog.errors import InputError

    if cases < 1 or timeout <= 0:
        raise InputError("--cases must be at least 1 and --timeout positive")
    with tempfile.TemporaryDirectory(prefix="mplog-fuzz-") as tmp:
        folder = Path(tmp)
        sources = synthesized_sources(folder / "sources", seed)
        if realdata is not None:
            sources += real_sources(realdata)
        (folder / "cases").mkdir()
        made = make_cases(sources, cases, seed, folder / "cases")
        outcomes = []
        for i, case in enumerate(made):
            for command in ("info", "extract") if extract else ("info",):
                outcome = run_case(case, command, timeout, folder / "out" / str(i))
                outcomes.append(outcome)
                if outcome.status not in ("ok", "error"):
                    typer.echo(
                        f"{outcome.status}: {command} {case.source.name} {case.mutation} ({case.detail}): "
                        f"{outcome.message}"
                    )
    counts = tally(outcomes)
    for key, row in sorted(counts.items()):
        typer.echo(f"{key}: " + ", ".join(f"{status} {n}" for status, n in row.items()))
    bad = sum(n for row in counts.values() for status, n in row.items() if status not in ("ok", "error"))
    typer.echo(f"{len(outcomes)} runs over {len(made)} cases: {bad} ended otherwise than in success or one error line")
    if output is not None:
        doc = {
            "cases_per_source": cases,
            "extract": extract,
            "counts": counts,
            "outcomes": list(OUTCOMES),
            "cases": [
                {
                    "source": o.case.source.name,
                    "storage": o.case.source.storage,
                    "mutation": o.case.mutation,
                    "detail": o.case.detail,
                    "command": o.command,
                    "status": o.status,
                    "message": o.message,
                    "seconds": round(o.seconds, 3),
                }
                for o in outcomes
            ],
        }
        write_bench(output, "fuzz", 1, doc)
