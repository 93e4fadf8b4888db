"""``mplog bench cluster``: time and peak memory of clustering N teleop-like MPs, exact and two-stage.

Every measurement runs in a fresh Python process (``python -m mplog.bench.cluster N METHOD ...``),
so its peak resident memory (``ru_maxrss``) belongs to that run alone. The time is that of
``build_library`` (features, clustering, the library's clusters); generating the MPs is not timed.
The MPs come from ``mplog.bench.teleop_primitives``, the same seed for every N, so the exact and the
two-stage run at one N cluster the same MPs.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from typing import Any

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

    from mplog.bench.teleop_primitives import synthetic_teleop_primitives
    from mplog.primitives.cluster import PRECLUSTERS, ClusterSettings, build_library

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


if __name__ == "__main__":
    n_arg, method_arg, seed_arg, pre_arg = sys.argv[1:5]
    result = run_here(int(n_arg), method_arg, int(seed_arg), int(pre_arg) or None)
    print(json.dumps(asdict(result)))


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
