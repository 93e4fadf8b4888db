"""``mplog bench cluster``: time and peak memory of clustering N teleop-like MPs, exact and two-stage.

Every measurement runs in a fresh Python process (``python -m mplog.bench.cluster N METHOD ...``),
so its peak resident memory (``ru_maxrss``) belongs to that run alone. The time is that of
``build_library`` (features, clustering, the library's clusters); generating the MPs is not timed.
The MPs come from ``mplog.sim.teleop_primitives``, the same seed for every N, so the exact and the
two-stage run at one N cluster the same MPs.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

from mplog.bench.record import Measured
from mplog.errors import MplogError

TARGET_SECONDS = 60.0
TARGET_PEAK_MB = 2048.0
TARGET_LOSS = 0.10
"""Target: 100,000 MPs in under 60 s and 2 GB; two-stage mean member distance within 10% of exact at 5,000."""


@dataclass(frozen=True)
class ClusterBench:
    n: int
    method: str
    seconds: float
    """Wall time of build_library."""
    peak_mb: float
    """Peak resident memory of the whole process (Python, numpy, scikit-learn, MPs, clustering)."""
    baseline_mb: float
    """Peak resident memory before clustering started (interpreter, imports and the MPs)."""
    clusters: int
    mean_distance: float
    max_distance: float
    converged: bool
    iterations: int
    """Affinity propagation iterations."""
    preclusters: int


def _maxrss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # kB on Linux


def run_here(n: int, method: str, seed: int = 0, preclusters: int | None = None) -> ClusterBench:
    """One measurement in this process (use ``measure`` for a clean peak memory)."""
    import sklearn.cluster  # noqa: F401  (imported before the clock starts)

    from mplog.primitives.cluster import PRECLUSTERS, ClusterSettings, build_library
    from mplog.sim.teleop_primitives import synthetic_teleop_primitives

    primitives = synthetic_teleop_primitives(duration=1.3 * n + 10, seed=seed)[:n]
    if len(primitives) < n:
        raise MplogError(f"the teleop generator gave {len(primitives)} MPs, fewer than {n}")
    settings = ClusterSettings(method=method, preclusters=preclusters or PRECLUSTERS, seed=seed)
    baseline = _maxrss_mb()
    start = time.perf_counter()
    library = build_library(primitives, settings)
    seconds = time.perf_counter() - start
    made = library.provenance["history"][-1]
    return ClusterBench(
        n=n,
        method=method,
        seconds=seconds,
        peak_mb=_maxrss_mb(),
        baseline_mb=baseline,
        clusters=len(library),
        mean_distance=made["mean_distance"],
        max_distance=made["max_distance"],
        converged=made["converged"],
        iterations=made["iterations"],
        preclusters=made["preclusters"],
    )


def measure(n: int, method: str, seed: int = 0, preclusters: int | None = None) -> ClusterBench:
    """One measurement in a fresh process."""
    cmd = [sys.executable, "-m", "mplog.bench.cluster", str(n), method, str(seed), str(preclusters or 0)]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        tail = done.stderr.strip().splitlines()[-1:] or ["no output"]
        raise MplogError(f"benchmark run {n} {method} failed: {tail[0]}")
    return ClusterBench(**json.loads(done.stdout.strip().splitlines()[-1]))


SIZES = (500, 1000, 2000, 5000, 10000, 30000, 100000)
"""The numbers of MPs clustered when none are given."""


def cluster_bench(sizes: Sequence[int], exact_up_to: int, two_stage_from: int, seed: int) -> Measured:
    """``mplog bench cluster``: exact clustering for every size up to ``exact_up_to``, two-stage from
    ``two_stage_from``, each measured in a fresh process (``measure``); two-stage against exact where both ran."""
    from mplog.progress import task

    sizes = sorted(set(sizes or SIZES))
    runs = [(k, "exact") for k in sizes if k <= exact_up_to] + [(k, "two-stage") for k in sizes if k >= two_stage_from]
    results = []
    with task("bench cluster", total=len(runs)) as advance:
        for k, method in runs:
            results.append(measure(k, method, seed))
            advance()
    lines: list[object] = [
        _table(results),
        "pre MB: peak memory before clustering (Python, imports, the MPs); mean d / max d: feature distance of "
        "MPs to their exemplar; * affinity propagation did not converge",
    ]
    by = {(r.n, r.method): r for r in results}
    for k in sizes:
        if (k, "exact") in by and (k, "two-stage") in by:
            e, t = by[(k, "exact")], by[(k, "two-stage")]
            change = t.mean_distance / e.mean_distance - 1.0
            verdict = "met" if abs(change) <= TARGET_LOSS else "MISSED"
            lines.append(
                f"N={k}: two-stage mean distance {100 * change:+.1f}% against exact (target within "
                f"{100 * TARGET_LOSS:g}%: {verdict}); {t.clusters} vs {e.clusters} clusters; "
                f"{t.seconds:.1f} s vs {e.seconds:.1f} s; peak {t.peak_mb:.0f} MB vs {e.peak_mb:.0f} MB"
            )
    largest = max(results, key=lambda r: (r.n, r.method == "two-stage"))
    fast = largest.seconds < TARGET_SECONDS
    small = largest.peak_mb < TARGET_PEAK_MB
    lines.append(
        f"bench cluster: largest run {largest.n} MPs ({largest.method}) in {largest.seconds:.1f} s "
        f"(target < {TARGET_SECONDS:g} s: {'met' if fast else 'MISSED'}), peak {largest.peak_mb:.0f} MB "
        f"(target < {TARGET_PEAK_MB:g} MB: {'met' if small else 'MISSED'}), {largest.clusters} clusters"
    )
    return Measured("cluster", 1, lines, {"seed": seed, "results": [asdict(r) for r in results]})


def _table(results: Sequence[ClusterBench]) -> Any:
    """The runs as a rich table."""
    from rich import box
    from rich.table import Table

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
    return table


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench cluster``: the largest run, and two-stage against exact where both ran."""
    runs = doc["results"]
    largest = max(runs, key=lambda r: (r["n"], r["method"] == "two-stage"))
    text = f"{largest['n']:,} MPs ({largest['method']}): {largest['seconds']:.1f} s, {largest['peak_mb']:.0f} MB"
    by = {(r["n"], r["method"]): r for r in runs}
    both = [n for n, m in by if m == "exact" and (n, "two-stage") in by]
    if both:
        n = max(both)
        change = by[(n, "two-stage")]["mean_distance"] / by[(n, "exact")]["mean_distance"] - 1.0
        text += f"; two-stage {100 * change:+.1f}% mean distance against exact at {n:,}"
    return text


if __name__ == "__main__":
    n_arg, method_arg, seed_arg, pre_arg = sys.argv[1:5]
    result = run_here(int(n_arg), method_arg, int(seed_arg), int(pre_arg) or None)
    print(json.dumps(asdict(result)))
