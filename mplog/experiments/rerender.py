"""Render an experiment's report again from its stored folder, without running anything.

Each experiment writes its record (``table1.json``, ``suite.json`` or ``hard.json``) and renders its report from
that record alone, so rendering it again here gives the same bytes a run gave, and a report whose wording changed
can be brought up to date without hours of simulation. Figures drawn from the record (the suite's and the hard
benchmark's) are drawn again; Table I's are drawn from the runs' trajectories, which the record does not keep, so
they stay as the run left them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mplog.errors import InputError
from mplog.experiments import hard_report, suite_report, table1_report
from mplog.experiments.hard import HARD_FORMAT_VERSION
from mplog.experiments.suite import SUITE_FORMAT_VERSION
from mplog.experiments.table1 import TABLE_FORMAT_VERSION
from mplog.io.jsonfile import read_document


@dataclass(frozen=True)
class Experiment:
    name: str
    """The experiment's command, its record's kind (``mplog.<name>``) and the record's file stem."""
    version: int
    write_report: Callable[[Path, dict[str, Any]], list[Path]]
    kept: str = ""
    """What the record cannot render, said in the summary."""


EXPERIMENTS = (
    Experiment("table1", TABLE_FORMAT_VERSION, table1_report.write_report, "figures/ are drawn by a run"),
    Experiment("suite", SUITE_FORMAT_VERSION, suite_report.write_report),
    Experiment("hard", HARD_FORMAT_VERSION, hard_report.write_report),
)


@dataclass(frozen=True)
class Rendered:
    experiment: Experiment
    record: Path
    written: list[Path]

    def describe(self) -> str:
        names = ", ".join(str(p) for p in self.written)
        kept = (
            f" ({self.experiment.kept}, from the trajectories the record does not keep)" if self.experiment.kept else ""
        )
        return f"{self.experiment.name}: rendered from {self.record}: {names}{kept}"


def find_record(folder: Path) -> tuple[Experiment, Path]:
    """The one experiment record in ``folder``; a one-line error where there is none or more than one."""
    if not folder.is_dir():
        raise InputError(f"{folder}: no such folder (expected an experiment's --output folder)")
    found = [(e, folder / f"{e.name}.json") for e in EXPERIMENTS if (folder / f"{e.name}.json").is_file()]
    if len(found) != 1:
        names = ", ".join(f"{e.name}.json" for e in EXPERIMENTS)
        what = "none" if not found else " and ".join(p.name for _, p in found)
        raise InputError(f"{folder}: expected one experiment record ({names}), found {what}")
    return found[0]


def rerender(folder: str | Path, output: str | Path | None = None) -> Rendered:
    """Write the report of the experiment stored in ``folder`` again, into ``output`` (default: ``folder``)."""
    experiment, record = find_record(Path(folder))
    doc = read_document(record, experiment.name, experiment.version)
    target = Path(output) if output is not None else Path(folder)
    return Rendered(experiment, record, experiment.write_report(target, doc))
