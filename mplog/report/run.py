"""``mplog report``'s whole job, callable from Python (``mplog demo`` ends with it): load the logs, report.

from mplog.report.run import report_logs
result = report_logs("capped.mcap", "reports/capped", reference="healthy.mcap")
print(result.verdict.sentence, result.markdown)
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from mplog.errors import InputError
from mplog.extraction import ExtractOptions
from mplog.progress import task
from mplog.report.degradation import DegradationConfig
from mplog.report.logs import load_log
from mplog.report.motion_only import MotionReportResult, make_motion_report
from mplog.report.pipeline import ReportResult, make_report
from mplog.report.verdict import Thresholds
from mplog.robot import Robot

LOG_EXTRACT = "extract-log"
REFERENCE_EXTRACT = "extract-reference"
"""Folders of the output that hold a bag's extraction (reused while the bag is unchanged)."""


def report_logs(
    log: str | Path,
    output: str | Path,
    reference: str | Path | None = None,
    robot: Robot | None = None,
    show_truth: bool = True,
    extract_options: ExtractOptions | None = None,
    config: DegradationConfig | None = None,
    thresholds: Thresholds | None = None,
    seed: int = 0,
    command: str = "",
    on_note: Callable[[str], None] | None = None,
) -> ReportResult | MotionReportResult:
    """Report on ``log`` (a bag or an extract output folder) against ``reference`` (a healthy one), into ``output``."""
    output = Path(output)
    robot = robot or Robot.load(None)
    if output.exists() and not output.is_dir():
        raise InputError(f"--output {output} is a file; the report is a folder (report.md, report.json, figures)")
    for given in (log, reference):
        if given is not None and not Path(given).exists():
            raise InputError(
                f"{given}: no such bag or folder; give a bag (.mcap, .db3, .bag) or an extract output folder"
            )
        if given is not None and Path(given).resolve() == output.resolve():
            raise InputError(f"--output {output} is the log {given} itself; the report goes into a folder of its own")
    with task("report: read the logs", total=2 if reference is not None else 1) as advance:
        log_data = load_log(
            log, output / LOG_EXTRACT, extract_options, on_note=on_note, robot=robot, seed=seed, commands_required=False
        )
        advance(1)
        if not log_data.judgeable:
            return make_motion_report(log_data, output, robot, command=command, seed=seed)
        ref_data = None
        if reference is not None:
            ref_data = load_log(
                reference, output / REFERENCE_EXTRACT, extract_options, on_note=on_note, robot=robot, seed=seed
            )
            advance(1)
    with task("report: estimate, judge, draw", total=4) as advance:
        return make_report(
            log_data,
            output,
            robot,
            reference=ref_data,
            show_truth=show_truth,
            config=config,
            thresholds=thresholds,
            seed=seed,
            command=command,
            on_progress=advance,
        )
