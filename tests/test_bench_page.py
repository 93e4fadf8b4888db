"""The benchmarks page is generated from the recorded benchmark outputs: the committed page is exactly what
``mplog bench page`` makes of ``reports/bench/``, its rows come from the bench modules' own renderers, and bad
input is one line and exit code 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mplog.bench import page, record, sim
from mplog.bench.plan import headline as plan_headline
from mplog.errors import InputError
from mplog.io.jsonfile import dumps_document

REPO = Path(__file__).resolve().parents[1]

RECORDED = {
    "command": "mplog bench sim --duration 2 --output reports/bench/sim.json",
    "started_utc": "2026-01-02T03:04:05+00:00",
    "ended_utc": "2026-01-02T03:06:05+00:00",
    "load_start": [1.25, 1.0, 0.5],
    "load_end": [2.5, 1.5, 0.75],
    "cpus": 2,
    "platform": "Linux-test",
    "python": "3.12.0",
    "mplog_version": "0.1.0",
    "git_commit": "0123456789abcdef0123456789abcdef01234567",
}

SIM_DOC = {
    "duration": 2.0,
    "time_step": 0.002,
    "reference_step": 0.001,
    "runs": [
        {"time_step": 0.001, "real_time_factor": 20.0, "cpu_real_time_factor": 25.0, "max_position_diff": 0.0},
        {"time_step": 0.002, "real_time_factor": 40.0, "cpu_real_time_factor": 51.25, "max_position_diff": 0.0123},
        {"time_step": 0.005, "real_time_factor": 90.0, "cpu_real_time_factor": 99.0, "max_position_diff": 0.05},
    ],
}
for _run, _end in zip(SIM_DOC["runs"], (0.0, 0.01, 0.04), strict=True):
    _run |= {"final_position_diff": _end, "max_yaw_diff": _end / 10}


def _write(folder: Path, name: str, body: dict, kind: str | None = None, version: int = 1) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.json"
    path.write_text(dumps_document(kind or f"bench_{name}", version, body))
    return path


def _bench(name: str) -> page.Bench:
    return next(b for b in page.BENCHES if b.name == name)


@pytest.mark.tooling
def test_the_committed_page_is_what_the_committed_reports_make() -> None:
    generated = page.render(REPO / "reports" / "bench")
    assert generated == (REPO / "docs" / "benchmarks.md").read_text(), (
        "docs/benchmarks.md differs from its reports: run `mplog bench page` (never edit its numbers by hand)"
    )


def test_every_bench_command_has_a_row_and_none_twice() -> None:
    from mplog.cli.bench import bench

    names = [b.name for b in page.BENCHES]
    assert len(names) == len(set(names))
    assert set(names) == {c.name for c in bench.registered_commands} - {"page"}


def test_a_recorded_row_shows_the_command_the_figures_and_when() -> None:
    line = page.row(_bench("sim"), {**SIM_DOC, "recorded": RECORDED})
    cells = [c.strip() for c in line.strip("|").split(" | ")]
    assert cells[0] == "`mplog bench sim --duration 2`"
    assert cells[2] == f"{sim.SIM_TARGET_RTF:g}x by CPU time"
    assert cells[3] == (
        "51.2x by CPU time (40.0x by the wall clock) at 2 ms; largest drift from 1 ms: 2 ms 1.23 cm, 5 ms 5.00 cm"
    )
    assert cells[4] == "2026-01-02 03:04 UTC, 2 min; load 1.2 to 2.5 on 2 CPUs; mplog 0.1.0 at 0123456"
    # The files a bench wrote are not its workload.
    tables = {**RECORDED, "command": "mplog bench plan --markdown /tmp/t.md --peers --output reports/bench/plan.json"}
    assert page.row(_bench("sim"), {**SIM_DOC, "recorded": tables}).startswith("| `mplog bench plan --peers` |")


def test_a_bench_without_its_file_says_it_was_not_recorded(tmp_path: Path) -> None:
    _write(tmp_path, "sim", {**SIM_DOC, "recorded": RECORDED})
    text = page.render(tmp_path)
    rows = {line.split(" | ")[0]: line for line in text.splitlines() if line.startswith("| `mplog bench")}
    assert "51.2x by CPU time" in rows["| `mplog bench sim --duration 2`"]
    assert rows["| `mplog bench plan`"].endswith("| not recorded | - |")
    assert sum(line.endswith("| not recorded | - |") for line in rows.values()) == len(page.BENCHES) - 1
    assert "## Refreshing this page" in text
    # The recorded bench has its section of figures, the others none.
    assert text.count("### `mplog bench ") == 1 and "### `mplog bench sim`" in text
    assert "| 2 | 51.2 | 40.0 | 1.23 | 1.00 | 0.0010 |" in text


def test_every_bench_has_its_section_and_the_plan_tables_read_back_from_its_record() -> None:
    """Every bench renders its figures from its document, and ``mplog bench plan``'s tables read back from the
    committed record are the ones the bench printed (its --markdown)."""
    from mplog.bench import plan
    from mplog.bench.details import DETAILS

    assert set(DETAILS) == {b.name for b in page.BENCHES}
    docs = page.read_reports(REPO / "reports" / "bench")
    text = page.render(REPO / "reports" / "bench")
    for name in docs:
        assert f"### `mplog bench {name}`" in text
    lines = plan.report_lines(plan.from_document(docs["plan"]))
    assert lines[2].startswith("| map | library | MPs | median ms |") and "\n".join(lines) in text


def test_the_plan_headline_reads_the_workloads_back() -> None:
    def result(ms: float, cost: float | None, optimum: float | None = None) -> dict:
        return {"cpu_ms": ms, "expansions": 10, "cost": cost, "length": 1.0, "replan_cpu_ms": ms / 2,
                "optimum_cost": optimum}  # fmt: skip

    workload = {"map_name": "lab", "kind": "short", "library": "designed", "primitives": 40}
    doc = {
        "settings": {"max_expansions": 10_000},
        "workloads": [
            {**workload, "results": [result(4.0, 1.02, 1.0), result(6.0, 2.0), result(50.0, None)]},
            {**workload, "kind": "large", "map_name": "warehouse", "results": [result(300.0, 5.0)]},
        ],
        "peers": [{"map": "lab (short)", "pairs": 1, "mplog_ms": 5.0, "mplog_length": 1.0, "ompl": "absent"}],
    }
    assert plan_headline(doc) == (
        "median CPU short 6.0-6.0 ms (1/3 failed), large 300.0-300.0 ms (0/1 failed); failed = stopped at 10,000 "
        "expansions; replanning 3.0-150.0 ms; cost at most +2.0% over weight 1; OMPL absent"
    )
    assert plan_headline({**doc, "peers": []}).endswith("; OMPL not run (no --peers)")


def test_write_bench_records_the_machine_load_date_and_command(tmp_path: Path) -> None:
    start = record.begin(["bench", "sim", "--output", "x y.json"])
    assert start.command == "mplog bench sim --output 'x y.json'"
    doc = json.loads(record.write_bench(tmp_path / "x.json", "sim", 1, {"figure": 1.5}).read_text())
    assert doc["format"] == "mplog.bench_sim" and doc["figure"] == 1.5
    recorded = doc["recorded"]
    assert recorded["command"] == start.command and recorded["started_utc"] == start.utc
    assert len(recorded["load_start"]) == 3 and len(recorded["load_end"]) == 3
    assert recorded["cpus"] >= 1 and recorded["python"] and recorded["platform"]
    commit = recorded["git_commit"]
    assert commit is None or len(commit.removesuffix("-dirty")) == 40


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda d: None, "no such folder"),
        (lambda d: _write(d, "plan", {"recorded": RECORDED}, kind="bench_sim"), "expected mplog.bench_plan"),
        (lambda d: _write(d, "sim", {"recorded": RECORDED}, version=9), "newer than this mplog reads"),
        (lambda d: _write(d, "sim", SIM_DOC), "does not record the machine"),
        (lambda d: _write(d, "speed", {"recorded": RECORDED}), "no benchmark is named 'speed'"),
        (lambda d: _write(d, "sim", {"recorded": RECORDED}), "lacks what its row needs"),
    ],
    ids=["missing folder", "wrong kind", "newer version", "no conditions", "unknown name", "incomplete"],
)
def test_bad_reports_are_one_line_errors(tmp_path: Path, make, message: str) -> None:
    folder = tmp_path / "reports"
    make(folder)
    with pytest.raises(InputError, match=message):
        page.render(folder)


def test_the_command_writes_the_page_and_refuses_bad_input(tmp_path: Path, mplog) -> None:
    _write(tmp_path / "reports", "sim", {**SIM_DOC, "recorded": RECORDED})
    out = tmp_path / "benchmarks.md"
    code, stdout, err = mplog("bench", "page", "--reports", tmp_path / "reports", "-o", out)
    assert code == 0, err
    written = out.read_text()
    assert written == page.render(tmp_path / "reports")
    assert stdout.startswith(f"wrote {out}: {len(page.BENCHES)} benchmarks, 1 recorded, not recorded: friction")
    _write(tmp_path / "reports", "plan", {"recorded": RECORDED}, kind="bench_sim")
    code, _, err = mplog("bench", "page", "--reports", tmp_path / "reports", "-o", out)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "expected mplog.bench_plan" in err
    assert out.read_text() == written, "a refused run leaves the page as it was"


def test_the_verdict_and_fleet_headlines_say_where_it_went_wrong_and_what_more_workers_gained() -> None:
    from mplog.bench import fleet, verdict

    verdicts = [{"duration": 20.0, "kind": "miss"}, {"duration": 20.0, "kind": "right"}]
    verdicts += [{"duration": 60.0, "kind": "right"}, {"duration": 60.0, "kind": "inconclusive"}]
    assert verdict.headline({"durations": [20.0, 60.0], "count": 1, "verdicts": verdicts}) == (
        "4 verdicts (1 healthy and 1 faulty logs of 20, 60 s): 2 right, 1 inconclusive, 0 false alarm, 1 miss, "
        "0 confusion; the wrong ones on 20 s logs"
    )
    summary = {"speedup_over_1_worker": {"dask, 1 workers": 1.0, "dask, 2 workers": 1.5}}
    doc = {"logs": 4, "summary": {**summary, "overhead_of_1_worker_over_loop": 0.25}}
    assert fleet.headline(doc) == "4 logs: over 1 worker 2 workers 1.50x; engine overhead over the loop +25%"
