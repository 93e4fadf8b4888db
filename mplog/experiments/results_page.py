"""``mplog experiment page``: the manual's results page, rendered from the committed experiment records
(``reports/<experiment>/<kind>.json``) with the reports' own tables, so that no number on it is typed by hand.
Each section names the command and the report it comes from; the reports hold the rest.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from mplog.errors import InputError
from mplog.experiments import hard_report, suite_report, table1_report
from mplog.experiments.rerender import find_record
from mplog.io.jsonfile import read_document
from mplog.text import markdown_table

Doc = dict[str, Any]

INTRO = """\
# Experiment results

The experiments' committed outputs, as their reports give them: generated from the records under `reports/`
by `mplog experiment page` (each section names the command that made it and the report with every run, figure
and statistic). The experiments page says what each experiment does and under which rules. Do not edit this
page by hand: a test renders it again from `reports/` and compares.
"""


def _table1(doc: Doc) -> list[str]:
    arms = list(doc["arms"])
    return [
        table1_report.rules_sentence(doc),
        "",
        *table1_report.results_table(arms, table1_report.cases(doc)),
        "",
        table1_report.check_sentence(doc["check"]["misses"], doc["xy_tolerance"]),
    ]


def _suite(doc: Doc) -> list[str]:
    return suite_report.family_table(doc["families"], list(doc["arms"]))


def _successes(cells: dict[str, dict[str, Any]], arms: Sequence[str], name: str) -> list[str]:
    return [name, *(f"{cells[a]['success']['successes']}/{cells[a]['success']['runs']}" for a in arms)]


def _hard(doc: Doc) -> list[str]:
    stats, arms = doc["stats"], list(doc["arms"])
    header = ("", *(f"`{a}`" for a in arms))
    families = [_successes(c, arms, f) for f, c in stats["by_family"].items() if f != "all"]
    worlds = [_successes(c, arms, f"`{w}`") for w, c in stats["by_world"].items()]
    return [
        *hard_report.arm_table(stats["by_family"]["all"]),
        "",
        "Successes per fault family:",
        "",
        *markdown_table(("family", *header[1:]), families),
        "",
        "Successes per world:",
        "",
        *markdown_table(("world", *header[1:]), worlds),
        "",
        "Paired on the same scenarios (exact McNemar; only the scenarios exactly one of the two solved count):",
        "",
        *hard_report.paired_table(stats["paired"]["all"]),
    ]


SECTIONS: tuple[tuple[str, str, Callable[[Doc], list[str]]], ...] = (
    ("table1", "Table I, ground truth", _table1),
    ("table1/onboard", "Table I, on board (KISS-ICP on the simulated VLP-16 for every arm)", _table1),
    ("suite", "The suite", _suite),
    ("hard", "The hard benchmark", _hard),
    ("hard-ablation", "The hard benchmark's ablation", _hard),
)
"""Folder under the reports, title, and what the page shows of its record."""


def _cost(doc: Doc) -> str:
    """What the record's runs cost: the invocation's wall time and each arm's mean CPU seconds a run."""
    runs = doc.get("runs") or doc.get("rows") or []
    arm = "arm" if runs and "arm" in runs[0] else "method"
    cpu = {a: [r["cpu_time"] for r in runs if r[arm] == a and r.get("cpu_time") is not None] for a in doc["arms"]}
    per_arm = ", ".join(f"`{a}` {sum(c) / len(c):.1f}" for a, c in cpu.items() if c)
    total = sum(sum(c) for c in cpu.values())
    return (
        f"Cost: {len(runs)} runs, {total:,.0f} CPU s in all (a run's mean by arm: {per_arm}); "
        f"{doc['wall_time']:,.0f} s of wall time for the invocation that wrote the record."
    )


def render(reports: Path) -> str:
    """The whole results page from the records under ``reports``."""
    lines = [INTRO]
    for folder, title, show in SECTIONS:
        experiment, record = find_record(reports / folder)
        doc = read_document(record, experiment.name, experiment.version)
        report = f"reports/{folder}/{experiment.name}.md"
        try:
            body = show(doc)
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{record}: lacks what its section needs ({exc!r})") from None
        lines += [
            f"## {title}",
            "",
            f"`{doc['command']}` (seed {doc['seed']}, mplog {doc['mplog_version']}); every run in `{report}`.",
            "",
            *body,
            "",
            _cost(doc),
            "",
        ]
    return "\n".join(lines)


def write_page(reports: Path, output: Path) -> str:
    """Write the page from ``reports`` to ``output``; its one-line summary."""
    from mplog.io.atomic import write_text

    write_text(output, render(reports))
    return f"wrote {output}: {len(SECTIONS)} experiments from {reports}"
