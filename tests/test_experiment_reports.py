"""An experiment's report is a function of its stored record: the committed reports render again from their JSON
byte for byte, a run's folder renders again to the same files (``mplog experiment report``), and a folder without
exactly one record is a one-line error."""

from __future__ import annotations

from pathlib import Path

import pytest

from mplog.experiments.rerender import find_record
from mplog.io.jsonfile import read_document

REPO = Path(__file__).resolve().parents[1]
COMMITTED = ("table1", "table1/onboard", "suite", "hard", "hard-ablation")


@pytest.mark.parametrize("name", COMMITTED)
def test_the_committed_reports_render_again_from_their_records(name: str) -> None:
    folder = REPO / "reports" / name
    experiment, record = find_record(folder)
    doc = read_document(record, experiment.name, experiment.version)
    (report,) = (p for p in folder.iterdir() if p.name == f"{experiment.name}.md")
    from importlib import import_module

    markdown = import_module(f"mplog.experiments.{experiment.name}_report").markdown
    assert markdown(doc) == report.read_text(), (
        f"reports/{name}/{report.name} is not what its record renders: run `mplog experiment report reports/{name}`"
    )


def test_a_folder_without_one_record_is_a_one_line_error(tmp_path: Path, mplog) -> None:
    code, _, err = mplog("experiment", "report", tmp_path / "absent")
    assert code == 2 and "no such folder" in err and err.count("\n") == 1
    code, _, err = mplog("experiment", "report", tmp_path)
    assert code == 2 and "expected one experiment record" in err and "found none" in err
    for name in ("suite.json", "hard.json"):
        (tmp_path / name).write_text("{}")
    code, _, err = mplog("experiment", "report", tmp_path)
    assert code == 2 and "found suite.json and hard.json" in err and err.count("\n") == 1
    (tmp_path / "hard.json").unlink()
    code, _, err = mplog("experiment", "report", tmp_path)
    assert code == 2 and "not an mplog file" in err


def test_the_committed_results_page_is_what_the_committed_records_make() -> None:
    from mplog.experiments.results_page import render

    assert render(REPO / "reports") == (REPO / "docs" / "results.md").read_text(), (
        "docs/results.md differs from its records: run `mplog experiment page` (never edit its numbers by hand)"
    )


def test_the_page_command_writes_the_page_and_refuses_a_folder_without_records(tmp_path: Path, mplog) -> None:
    out = tmp_path / "results.md"
    code, stdout, err = mplog("experiment", "page", "--reports", REPO / "reports", "-o", out)
    assert code == 0, err
    assert stdout == f"wrote {out}: 5 experiments from {REPO / 'reports'}\n"
    assert out.read_text() == (REPO / "docs" / "results.md").read_text()
    code, _, err = mplog("experiment", "page", "--reports", tmp_path, "-o", out)
    assert code == 2 and err.count("\n") == 1 and "no such folder" in err
