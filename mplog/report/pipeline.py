"""A degradation report from loaded logs: estimate, judge, draw, write.

``make_report`` is what ``mplog report`` (and ``mplog demo``) call once the logs are loaded; it writes
``report.md``, ``report.html`` (the same, self-contained), ``report.json`` and the PNG figures into one
folder and returns what it found.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mplog.io.atomic import write_text
from mplog.io.jsonfile import write_document
from mplog.learned_limits import learn_limits
from mplog.primitives.cluster import ClusterSettings, build_library
from mplog.primitives.library import Library
from mplog.report import figures
from mplog.report.changepoint import estimate_change_point
from mplog.report.degradation import Degradation, DegradationConfig, Fit, estimate_degradation
from mplog.report.document import (
    REPORT_FORMAT_VERSION,
    EncoderSummary,
    ReportContent,
    report_json,
    report_markdown,
)
from mplog.report.html import report_html
from mplog.report.inputs import LogData
from mplog.report.truth import TruthValues
from mplog.report.verdict import Thresholds, Verdict, judge
from mplog.robot import Robot
from mplog.timeseries import WheelSpeeds


@dataclass(frozen=True)
class ReportResult:
    verdict: Verdict
    estimates: Degradation
    reference_estimates: Degradation | None
    markdown: Path
    html: Path
    json: Path
    figures: tuple[Path, ...]


def make_report(
    log: LogData,
    output: str | Path,
    robot: Robot,
    reference: LogData | None = None,
    show_truth: bool = True,
    config: DegradationConfig | None = None,
    thresholds: Thresholds | None = None,
    seed: int = 0,
    command: str = "",
    on_progress: Callable[[float], None] | None = None,
) -> ReportResult:
    """Estimate ``log`` (and ``reference``), judge it, and write the report into ``output``.

    ``show_truth`` adds the simulator's truth where a log carries it, in a section of its own.
    ``on_progress`` is called with 1 after each of the four steps (estimates, reference, figures, documents).
    """
    output = Path(output)
    config = config or DegradationConfig()
    thresholds = thresholds or Thresholds()
    advance = on_progress or (lambda amount: None)

    estimates, fit = _estimate(log, robot, config, seed)
    advance(1)
    ref_estimates, ref_fit = _estimate(reference, robot, config, seed) if reference is not None else (None, None)
    advance(1)
    verdict = judge(estimates, robot, ref_estimates, thresholds)
    change_point = estimate_change_point(fit, float(log.commands.t[0]), seed=seed)

    libraries = (library_of(log, robot, seed), library_of(reference, robot, seed) if reference is not None else None)
    captions = _draw(log, fit, reference, ref_fit, libraries, output)
    advance(1)
    truth = TruthValues.from_truth(log.truth, robot.max_wheel_speed) if show_truth and log.truth is not None else None
    content = ReportContent(
        log=log,
        estimates=estimates,
        verdict=verdict,
        robot=robot,
        thresholds=thresholds,
        config=config,
        seed=seed,
        reference=reference,
        reference_estimates=ref_estimates,
        encoders=encoder_summary(fit, log.joint_states) if log.joint_states is not None else None,
        truth=truth,
        figures=tuple(captions),
        libraries=tuple(None if lib is None else (len(lib), lib.member_count) for lib in libraries),  # type: ignore[arg-type]
        command=command,
        change_point=change_point,
        limits=learn_limits(log.trajectory, log.commands),
    )
    markdown, html, doc = _write_documents(content, output)
    advance(1)
    figure_paths = tuple(output / name for name, _ in captions)
    return ReportResult(verdict, estimates, ref_estimates, markdown, html, doc, figure_paths)


def _estimate(log: LogData, robot: Robot, config: DegradationConfig, seed: int) -> tuple[Degradation, Fit]:
    return estimate_degradation(log.trajectory, log.commands, robot, config, seed, log.smoothing, log.pitch)


def _write_documents(content: ReportContent, output: Path) -> tuple[Path, Path, Path]:
    """``report.md``, ``report.html`` (the same Markdown, figures embedded) and ``report.json``."""
    text = report_markdown(content)
    markdown = write_text(output / "report.md", text)
    title = f"Degradation report: {content.log.name}"
    html = write_text(output / "report.html", report_html(text, output, content.figures, content.verdict.status, title))
    doc = write_document(output / "report.json", "report", REPORT_FORMAT_VERSION, report_json(content))
    return markdown, html, doc


def library_of(log: LogData, robot: Robot, seed: int) -> Library | None:
    """The log's library, or one clustered from its motion primitives (None with fewer than two)."""
    if log.library is not None:
        return log.library
    if len(log.primitives) < 2:
        return None
    return build_library(log.primitives, ClusterSettings(seed=seed), robot)


def _draw(
    log: LogData,
    fit: Fit,
    reference: LogData | None,
    ref_fit: Fit | None,
    libraries: tuple[Library | None, Library | None],
    output: Path,
) -> list[tuple[str, str]]:
    """Every figure, and its caption."""
    out = []
    figures.twist_figure(fit, output / "twist.png", log.name)
    out.append(("twist.png", "Commanded against observed forward speed and yaw rate over time, with the fitted model."))
    figures.wheels_figure(fit, output / "wheels.png", log.name, ref_fit, log.joint_states)
    what = "Commanded against achieved wheel speed per side, derived from the trajectory"
    if log.joint_states is not None:
        what += "; the joint states (wheel encoders) overlaid"
    out.append(("wheels.png", what + "."))
    if any(lib is not None for lib in libraries):
        figures.library_figure(libraries[0], libraries[1], output / "library.png", log.name)
        against = " against the reference's" if libraries[1] is not None else ""
        out.append(
            (
                "library.png",
                f"The log's motion primitive library{against}: exemplars' end poses and headings, relative to each "
                "MP's start, every MP's end pose faint behind them.",
            )
        )
    figures.trajectory_figure(log.trajectory, log.grid, output / "trajectory.png", log.name)
    out.append(("trajectory.png", "The trajectory on the log's map." if log.grid is not None else "The trajectory."))
    return out


def encoder_summary(fit: Fit, encoders: WheelSpeeds, shortfall: float = 0.1) -> EncoderSummary:
    """What the joint states say, on the fit's samples and through its filter."""
    r = fit.response
    speeds = r.filtered(encoders.at(r.fine_t))[fit.used]
    commanded = fit.commanded_wheels()[fit.used]
    inside = (r.t[fit.used] >= encoders.t[0]) & (r.t[fit.used] <= encoders.t[-1])
    speeds, commanded = speeds[inside], commanded[inside]
    moving = np.abs(commanded) > 1.0
    short = moving & (np.abs(speeds) < (1.0 - shortfall) * np.abs(commanded))
    top = np.abs(speeds).max(axis=0) if len(speeds) else np.zeros(2)
    seconds = short.sum(axis=0) * r.sample_step
    return EncoderSummary((float(top[0]), float(top[1])), (float(seconds[0]), float(seconds[1])))
