"""``mplog bench page``: the manual's benchmarks page, rendered from the committed benchmark outputs
(``reports/bench/<name>.json``, each written by ``mplog bench <name> --output``), so that no figure on it is
typed by hand. What each benchmark measures and its target live here and in the bench modules' constants; the
measured cell comes from the bench module's own ``headline`` of its document, and each recorded benchmark's
section below the table from ``details`` (the tables its command prints), which the other pages of the manual
link to instead of repeating numbers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

from mplog.bench import (
    adapt,
    baseline,
    cluster,
    consistency,
    extract,
    fleet,
    fuzz,
    navigate,
    plan,
    planar,
    real,
    report,
    sim,
    synth,
    verdict,
)
from mplog.bench.details import DETAILS
from mplog.errors import InputError
from mplog.io.jsonfile import read_document


@dataclass(frozen=True)
class Bench:
    name: str
    """The command after ``mplog bench``, its document's kind (``mplog.bench_<name>``) and its file's stem."""
    measures: str
    target: str
    headline: Callable[[dict[str, Any]], str]
    version: int = 1
    """The newest version of its document this page reads."""


BENCHES: tuple[Bench, ...] = (
    Bench(
        "sim",
        "DART real-time factor over 60 s of varied commands; drift between 1, 2 and 5 ms steps",
        f"{sim.SIM_TARGET_RTF:g}x by CPU time",
        sim.headline,
    ),
    Bench(
        "friction",
        "in-place turn and start from rest over a friction sweep, and the in-place yaw rate over the compass headings",
        f"spread over headings at most {100 * sim.HEADING_SPREAD_TARGET:g}%",
        sim.friction_headline,
    ),
    Bench(
        "synth",
        "`mplog synth` of 60 s at the default resolution against real time, split into DART, teleop, ray casting, "
        "writing",
        f"faster than real time (> {synth.SYNTH_TARGET_RTF:g}x)",
        synth.headline,
    ),
    Bench(
        "extract",
        "`mplog extract` of the 200 s lab log against bare KISS-ICP `register_frame` over the same decoded scans",
        f"ratio <= {extract.OVERHEAD_TARGET:g}",
        extract.headline,
    ),
    Bench(
        "cluster",
        "time and peak memory of exact and two-stage clustering of generated teleop MPs, one process per run",
        f"100,000 MPs < {cluster.TARGET_SECONDS:g} s, < {cluster.TARGET_PEAK_MB / 1024:g} GB; two-stage within "
        f"{100 * cluster.TARGET_LOSS:g}% of exact",
        cluster.headline,
    ),
    Bench(
        "plan",
        "MP A* over seeded random start/goal pairs on lab, open, a 50 m strewn map and a 100 m x 60 m warehouse, "
        "designed and learned libraries; OMPL beside it with `--peers`",
        f"medians short <= {plan.TARGETS_MS['short']:g} ms, cross <= {plan.TARGETS_MS['cross']:g} ms, large <= "
        f"{plan.TARGETS_MS['large']:g} ms (p95 {plan.LARGE_P95_MS:g} ms); replanning <= {plan.REPLAN_TARGET_MS:g} ms; "
        f"cost within {100 * plan.COST_EXCESS_TARGET:g}%",
        plan.headline,
        plan.DOCUMENT_VERSION,
    ),
    Bench(
        "navigate",
        "adaptive navigation to both lab goals, healthy and under the three caps: real-time factor, slowest "
        "replanning step",
        f"{navigate.NAVIGATE_TARGET_RTF:g}x; a replanning step shorter than one primitive",
        navigate.headline,
    ),
    Bench(
        "consistency",
        "healthy end-pose errors replaying a healthy library's plans (where the CCDMP thresholds come from)",
        "none (it measures the thresholds)",
        consistency.headline,
    ),
    Bench(
        "adapt",
        "every arm of ours on seeded doorway scenarios under severe and compound faults, Wilson intervals, McNemar "
        "against no-adapt",
        "adaptation beats no-adapt outside the intervals",
        adapt.headline,
    ),
    Bench(
        "dwa",
        "the DWA baseline to both lab goals, healthy and under the caps: real-time factor, control cycle time",
        "none (a baseline's speed)",
        baseline.headline,
    ),
    Bench(
        "mppi",
        "Nav2 with MPPI to both lab goals, healthy and under the caps: control cycle time at Nav2's batch "
        "(2000 x 56), real-time factor",
        "one cycle within the control period",
        baseline.headline,
    ),
    Bench(
        "fleet",
        "a synthesized fleet (default 4 robots x 5 days of 6 s) extracted by a plain loop, then by "
        "`mplog fleet extract` on 1 and `--workers` local workers: wall time, task CPU",
        f"2 workers at least {fleet.SPEEDUP_TARGET:g}x faster than 1; engine overhead under "
        f"{100 * fleet.OVERHEAD_TARGET:g}%",
        fleet.headline,
    ),
    Bench(
        "fuzz",
        "damaged copies of small synthesized bags of every storage through `info` and `extract`",
        "no traceback, hang or changed input",
        fuzz.headline,
    ),
    Bench(
        "planar",
        "KISS-ICP on the VLP-16 against a planar lidar on the same drive, against the ground truth",
        "none (it compares)",
        planar.headline,
    ),
    Bench(
        "real",
        "`mplog extract` on real robots' recordings: the lidar alone and fused against the wheel odometry, and every "
        "planar scan matcher",
        f"lidar alone: path within {100 * real.PATH_TARGET:g}%, turning within {100 * real.TURN_TARGET:g}%; fused ATE "
        f"<= {100 * real.FUSED_ATE_TARGET:g} cm; <= {real.SECONDS_TARGET:g} s a minute",
        real.headline,
    ),
    Bench(
        "report",
        "degradation estimates of synthesized faulty 200 s logs against their truth",
        f"caps within {100 * report.CAP_TOLERANCE:g}%, radius ratio within {100 * report.RATIO_TOLERANCE:g}%",
        report.headline,
    ),
    Bench(
        "verdict",
        "the verdict on 20 healthy and 20 faulty logs each of 20, 60 and 200 s, against the nominal robot and a "
        "healthy reference",
        "no false alarm, no miss, no confusion",
        verdict.headline,
    ),
)

INTRO = """\
# Benchmarks

Benchmarks run a fixed workload and print what they measured (speed and accuracy targets live here,
not in timed unit tests); each takes `--help`, and `--output FILE` writes its figures as versioned JSON
(`mplog.bench_<command>`) together with the machine (CPUs, platform, Python), the load average at its
start and end, the UTC date, mplog's version and git commit, and the exact command line.

The table below is generated from those files (`reports/bench/<command>.json`) by `mplog bench page`;
the pages of each stage give the details. The command column is the recorded command line (without the
files it wrote, `--output` and `--markdown`): a run on a workload other than the default shows it there.
Wall-clock figures depend on the load: the machine these ran on has the CPUs given in the last column and
was shared with other work, and the 1-minute load average at the start and end of each run is given beside
its figures.
"""

REFRESH = """\
## Refreshing this page

Run a benchmark with `--output reports/bench/<command>.json` (one at a time: they share the machine
with each other otherwise), then regenerate the page and commit both:

```
mplog bench sim --output reports/bench/sim.json
mplog bench page --reports reports/bench -o docs/benchmarks.md
```

Do not edit the table by hand: a test regenerates it from `reports/bench/` and compares.
"""

HEADER = (
    "| command | what it measures | target | measured | measured at |",
    "| --- | --- | --- | --- | --- |",
)


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


FILE_OPTIONS = ("--output", "--markdown")
"""Options that name where a bench wrote its figures (this very document, its tables): not the workload."""


def _command(recorded: dict[str, Any]) -> str:
    """The recorded command line without the files it wrote (``FILE_OPTIONS``)."""
    words = recorded["command"].split(" ")
    for option in FILE_OPTIONS:
        if option in words:
            i = words.index(option)
            del words[i : i + 2]
    return " ".join(words)


def _when(recorded: dict[str, Any]) -> str:
    start = datetime.fromisoformat(recorded["started_utc"])
    minutes = (datetime.fromisoformat(recorded["ended_utc"]) - start).total_seconds() / 60.0
    took = f"{minutes:.0f} min" if minutes >= 1 else "under 1 min"
    commit = recorded["git_commit"]
    at = f"mplog {recorded['mplog_version']}"
    if commit:
        at += f" at {commit[:7]}" + ("-dirty" if commit.endswith("-dirty") else "")
    return (
        f"{start:%Y-%m-%d %H:%M} UTC, {took}; load {recorded['load_start'][0]:.1f} to "
        f"{recorded['load_end'][0]:.1f} on {recorded['cpus']} CPUs; {at}"
    )


def row(bench: Bench, doc: dict[str, Any] | None) -> str:
    """One benchmark's row: its recorded figures, or plainly that it has not been recorded."""
    if doc is None:
        cells = [f"`mplog bench {bench.name}`", bench.measures, bench.target, "not recorded", "-"]
    else:
        recorded = doc["recorded"]
        cells = [f"`{_command(recorded)}`", bench.measures, bench.target, bench.headline(doc), _when(recorded)]
    return "| " + " | ".join(_cell(c) for c in cells) + " |"


def read_reports(folder: Path) -> dict[str, dict[str, Any]]:
    """The benchmark documents in ``folder`` by name; a one-line error for a missing folder, a file of
    another kind or version, a document without its recorded conditions, or a file no benchmark writes."""
    if not folder.is_dir():
        raise InputError(f"{folder}: no such folder (expected the benchmark outputs, <command>.json)")
    known = {b.name: b for b in BENCHES}
    docs = {}
    for path in sorted(folder.glob("*.json")):
        bench = known.get(path.stem)
        if bench is None:
            raise InputError(f"{path}: no benchmark is named {path.stem!r} (known: {', '.join(known)})")
        doc = read_document(path, f"bench_{bench.name}", bench.version)
        if not isinstance(doc.get("recorded"), dict):
            raise InputError(f"{path}: does not record the machine, load and command it was measured with; run again")
        docs[bench.name] = doc
    return docs


DETAILS_INTRO = """\
## What each benchmark measured

Each recorded benchmark's own figures, from the same files: the tables its command prints. The other pages of
this manual link here rather than repeat them.
"""


def anchor(name: str) -> str:
    """The page's anchor of a benchmark's section (``benchmarks.md#<anchor>``)."""
    return f"mplog-bench-{name}"


def details(bench: Bench, doc: dict[str, Any]) -> list[str]:
    """A recorded benchmark's section: its command line, then its figures."""
    return [f"### `mplog bench {bench.name}`", "", f"`{_command(doc['recorded'])}`", "", *DETAILS[bench.name](doc), ""]


def render(folder: Path) -> str:
    """The whole benchmarks page from the documents in ``folder``."""
    docs = read_reports(folder)
    lines = list(HEADER)
    sections: list[str] = []
    for bench in BENCHES:
        try:
            lines.append(row(bench, docs.get(bench.name)))
            if bench.name in docs:
                sections += details(bench, docs[bench.name])
        except (KeyError, TypeError, ValueError, StopIteration) as exc:
            raise InputError(f"{folder / bench.name}.json: lacks what its row needs ({exc!r})") from None
    text = INTRO + "\n" + "\n".join(lines) + "\n\n"
    if sections:
        text += DETAILS_INTRO + "\n" + "\n".join(sections) + "\n"
    return text + REFRESH


def write_page(reports: Path, output: Path) -> str:
    """``mplog bench page``: write the page from the documents in ``reports`` to ``output``; its one-line summary."""
    from mplog.io.atomic import write_text

    text = render(reports)
    recorded = read_reports(reports)
    missing = [b.name for b in BENCHES if b.name not in recorded]
    write_text(output, text)
    return f"wrote {output}: {len(BENCHES)} benchmarks, {len(recorded)} recorded" + (
        f", not recorded: {', '.join(missing)}" if missing else ""
    )
