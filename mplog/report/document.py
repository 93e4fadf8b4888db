"""The report's two documents: ``report.md`` for people (verdict first, then numbers, then figures) and
``report.json`` (``mplog.report`` v1) with the same numbers for machines."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from mplog import __version__
from mplog.learned_limits import LearnedLimits
from mplog.report.changepoint import ChangePoint
from mplog.report.degradation import SIDES, Degradation, DegradationConfig, Estimate, SideResponse
from mplog.report.inputs import LogData
from mplog.report.truth import TruthValues
from mplog.report.verdict import Thresholds, Verdict
from mplog.robot import Robot

REPORT_FORMAT_VERSION = 1


@dataclass(frozen=True)
class EncoderSummary:
    """What the wheel encoders (joint states) say, per side: shown beside the estimates, never used by them."""

    max_speed: tuple[float, float]
    """rad/s, the largest |speed| per side (through the same filter as the commands)."""
    shortfall_seconds: tuple[float, float]
    """Seconds in which a side turned more than 10% slower than commanded (commands above 1 rad/s)."""


@dataclass(frozen=True)
class ReportContent:
    """Everything the documents say."""

    log: LogData
    estimates: Degradation
    verdict: Verdict
    robot: Robot
    thresholds: Thresholds
    config: DegradationConfig
    seed: int
    reference: LogData | None = None
    reference_estimates: Degradation | None = None
    encoders: EncoderSummary | None = None
    truth: TruthValues | None = None
    figures: tuple[tuple[str, str], ...] = ()
    """(file name, caption) of each figure, in order."""
    libraries: tuple[tuple[int, int] | None, tuple[int, int] | None] = (None, None)
    """(exemplars, MPs) of the log's and the reference's motion primitive libraries."""
    command: str = ""
    change_point: ChangePoint | None = None
    """Whether and when the behaviour changed during the log (None for a log too short to split)."""
    limits: LearnedLimits | None = None
    """The top speed and turn rate the log shows against its commands (``mplog.learned_limits``)."""


def report_json(content: ReportContent) -> dict[str, Any]:
    """The body of ``report.json``."""
    c = content
    return {
        "command": c.command,
        "seed": c.seed,
        "verdict": c.verdict.to_dict(),
        "log": _log_summary(c.log),
        "estimates": c.estimates.to_dict(),
        "reference": None if c.reference is None else _log_summary(c.reference),
        "reference_estimates": None if c.reference_estimates is None else c.reference_estimates.to_dict(),
        "baseline": c.verdict.baseline,
        "limits": None if c.limits is None else c.limits.to_dict(),
        "robot_assumed": c.robot.assumed or None,
        "nominal": {
            "robot": c.robot.name,
            "wheel_radius": c.robot.wheel_radius,
            "track_width": c.robot.track_width,
            "max_wheel_speed": c.robot.max_wheel_speed,
        },
        "thresholds": asdict(c.thresholds),
        "settings": _settings(c.config),
        "encoders": None if c.encoders is None else asdict(c.encoders),
        "truth": None if c.truth is None else c.truth.to_dict(),
        "change_point": None if c.change_point is None else c.change_point.to_dict(),
        "libraries": {
            role: None if size is None else {"exemplars": size[0], "primitives": size[1]}
            for role, size in zip(("log", "reference"), c.libraries, strict=True)
        },
        "figures": [{"file": f, "caption": caption} for f, caption in c.figures],
    }


def report_markdown(content: ReportContent) -> str:
    """``report.md``: the verdict in plain words, then the numbers, then the figures."""
    c = content
    lines = [f"# Degradation report: {c.log.name}", "", f"**Verdict.** {c.verdict.sentence}", ""]
    lines += [_inputs_paragraph(c), ""]
    lines += ["## Estimates", "", *_estimates_table(c), ""]
    lines += [_method_paragraph(c), ""]
    if c.limits is not None:
        lines += ["## Limits the log shows", "", *(f"- {sentence}." for sentence in c.limits.sentences()), ""]
    if c.change_point is not None:
        lines += ["## When the behaviour changed", "", *c.change_point.markdown(), ""]
    if c.encoders is not None:
        lines += ["## What the wheel encoders say (joint states; not used for the estimates)", ""]
        lines += _encoder_table(c.encoders, c.estimates)
        lines += [
            "",
            "A soft tyre or a slipping wheel turns at the commanded speed while the robot moves less, so the "
            "encoders can look healthy when the motion is not: the estimates above come from the trajectory.",
            "",
        ]
    if c.truth is not None:
        lines += ["## Simulator truth (known faults of this synthesized log; not used for the estimates)", ""]
        lines += _truth_table(c.truth, c.estimates, c.change_point)
        lines += [""]
    if c.figures:
        lines += ["## Figures", ""]
        for name, caption in c.figures:
            lines += [f"![{caption}]({name})", "", f"*{caption}*", ""]
    lines += [f"mplog {__version__}" + (f"; `{c.command}`" if c.command else "") + f"; seed {c.seed}.", ""]
    return "\n".join(lines)


# --- pieces ------------------------------------------------------------------------------------


def _log_summary(log: LogData) -> dict[str, Any]:
    t = log.trajectory
    return {
        "name": log.name,
        "source": log.source,
        "localization": log.localization,
        "duration": t.duration,
        "path_length": t.path_length(),
        "poses": len(t),
        "commands": len(log.commands),
        "motion_primitives": len(log.primitives),
        "has_map": log.grid is not None,
        "has_joint_states": log.joint_states is not None,
    }


def _settings(config: DegradationConfig) -> dict[str, Any]:
    d = asdict(config)
    d["lags"] = list(config.lags)
    return d


def _inputs_paragraph(c: ReportContent) -> str:
    log = c.log
    e = c.estimates
    text = (
        f"Log: `{log.source}`, {log.trajectory.duration:.0f} s with {e.moving_seconds:.0f} s of commanded motion, "
        f"{log.trajectory.path_length():.1f} m driven; trajectory from {log.localization}, commands from the "
        f"velocity command topic."
    )
    if e.sloped_seconds:
        text += f" {e.sloped_seconds:.0f} s more of motion on slopes are left out of the estimates."
    log_lib, ref_lib = c.libraries
    if log_lib is not None:
        text += f" Its motion primitive library: {log_lib[0]} exemplars of {log_lib[1]} MPs."
    if c.reference is not None:
        ref = c.reference
        text += (
            f" Healthy reference: `{ref.source}` ({ref.trajectory.duration:.0f} s, trajectory from {ref.localization});"
            " every change is stated against it."
        )
        if ref_lib is not None:
            text += f" The reference's library: {ref_lib[0]} exemplars of {ref_lib[1]} MPs."
    else:
        r = c.robot
        if r.assumed:
            text += f" **Robot assumed:** {r.assumed}; every nominal value below is that robot's."
        text += (
            f" No healthy reference: the baseline is the nominal `{r.name}` description (wheel radius "
            f"{r.wheel_radius:g} m, track {r.track_width:g} m, top wheel speed {r.max_wheel_speed:g} rad/s, equal "
            "radii, speed gain 1). The effective track scale is not judged without a reference"
            + (": a skid steer's wheel scrub alone puts it well above 1." if r.drive == "skid-steer" else ".")
        )
    return text


def _fmt(e: Estimate | None, digits: int) -> tuple[str, str]:
    if e is None:
        return "", ""
    return f"{e.value:.{digits}f}", f"{e.low:.{digits}f} to {e.high:.{digits}f}"


def _top(side: SideResponse) -> tuple[str, str]:
    if side.cap is not None:
        value, interval = _fmt(side.cap, 2)
        return f"{value} (saturates)", interval
    return f"at least {side.max_commanded:.2f} (no saturation)", ""


def _change(value: float, base: float) -> str:
    return f"{100 * (value / base - 1):+.1f}%" if np.isfinite(base) and base != 0 else ""


def _estimates_table(c: ReportContent) -> list[str]:
    e, ref, th, robot = c.estimates, c.reference_estimates, c.thresholds, c.robot
    base_name = "reference" if ref is not None else f"nominal {robot.name}"
    rows = [
        f"| quantity | this log | 95% interval | {base_name} | change | a fault beyond |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for name in SIDES:
        side = e.side(name)
        value, interval = _top(side)
        reference = _top(ref.side(name))[0] if ref is not None else f"{robot.max_wheel_speed:g} (motor limit)"
        rim = f"; {side.cap.value * side.effective_radius.value:.2f} m/s at the rim" if side.cap is not None else ""
        rows.append(f"| {name} top wheel speed (rad/s{rim}) | {value} | {interval} | {reference} | | saturation |")
    for name in SIDES:
        side = e.side(name)
        value, interval = _fmt(side.effective_radius, 4)
        base = ref.side(name).effective_radius.value if ref is not None else robot.wheel_radius
        rows.append(
            f"| {name} effective wheel radius (m) | {value} | {interval} | {base:.4f} | "
            f"{_change(side.effective_radius.value, base)} | |"
        )
    for label, est, base, tol in (
        (
            "wheel radius ratio left/right (UMBmark E_d)",
            e.radius_ratio,
            ref.radius_ratio.value if ref else 1.0,
            th.radius_ratio,
        ),
        (
            "effective track scale (UMBmark E_b)",
            e.track_scale,
            ref.track_scale.value if ref else np.nan,
            th.track_scale,
        ),
        ("speed gain", e.speed_gain, ref.speed_gain.value if ref else 1.0, th.speed_gain),
    ):
        value, interval = _fmt(est, 3)
        shown = f"{base:.3f}" if np.isfinite(base) else "not judged"
        limit = f"±{100 * tol:g}%" if np.isfinite(base) else ""
        rows.append(f"| {label} | {value} | {interval} | {shown} | {_change(est.value, base)} | {limit} |")
    ref_lag = f"{ref.lag.value:.2f}" if ref is not None else ""
    value, interval = _fmt(e.lag, 2)
    rows.append(f"| command-to-motion lag (s) | {value} | {interval} | {ref_lag} | | |")
    ref_rms = f"{ref.residual_rms[0]:.3f}, {ref.residual_rms[1]:.3f}" if ref is not None else ""
    rows.append(
        f"| fit residual RMS (v m/s, w rad/s) | {e.residual_rms[0]:.3f}, {e.residual_rms[1]:.3f} | | {ref_rms} | | |"
    )
    return rows


def _method_paragraph(c: ReportContent) -> str:
    e, cfg = c.estimates, c.config
    smoothed = (
        f" (after the {c.log.smoothing:g} s local fit extract smoothed it with, which the commands get too)"
        if c.log.smoothing > 0
        else ""
    )
    return (
        "How: the trajectory is differentiated (Savitzky-Golay over "
        f"{cfg.response.smoothing_window:g} s){smoothed} into forward speed and yaw rate, and the commands pass "
        "through the same filter. A model of the drive is fitted by robust least squares: each side delivers its "
        "commanded wheel speed up to a cap (a hinge), rolls on its own effective radius, and yaws over an effective "
        f"track (wheel scrub). {e.samples} samples; intervals are 2.5 to 97.5 percentiles of {cfg.bootstrap} bootstrap "
        f"refits over {cfg.response.block_seconds:g} s windows. A side saturates when it was commanded past its "
        f"fitted cap (by {100 * cfg.saturation_margin:g}%) for at least {cfg.min_saturated_seconds:g} s; left "
        f"{e.left.seconds_past_cap:.1f} s, right {e.right.seconds_past_cap:.1f} s. What the log gives the verdict to "
        f"judge by: {e.distance:.1f} m driven, {e.turn_angle:.1f} rad turned, and a side that does not saturate "
        f"is known uncapped up to {e.left.uncapped_to:.1f} rad/s (left) and {e.right.uncapped_to:.1f} rad/s (right)."
    )


def _encoder_table(enc: EncoderSummary, e: Degradation) -> list[str]:
    rows = ["| side | largest encoder speed (rad/s) | seconds >10% below command | trajectory-based top speed |"]
    rows.append("| --- | --- | --- | --- |")
    for s, name in enumerate(SIDES):
        rows.append(f"| {name} | {enc.max_speed[s]:.2f} | {enc.shortfall_seconds[s]:.1f} | {_top(e.side(name))[0]} |")
    return rows


def _truth_table(truth: TruthValues, e: Degradation, cp: ChangePoint | None) -> list[str]:
    rows = [f"Faults: {truth.faults}.", "", "| quantity | truth | estimate | error |", "| --- | --- | --- | --- |"]
    for name, true_cap in (("left", truth.left_cap), ("right", truth.right_cap)):
        side = e.side(name)
        est = side.cap.value if side.cap is not None else None
        shown_true = f"{true_cap:.2f}" if true_cap is not None else "none"
        shown_est = f"{est:.2f}" if est is not None else f"none (followed up to {side.max_commanded:.2f})"
        err = f"{100 * (est / true_cap - 1):+.1f}%" if est is not None and true_cap is not None else ""
        rows.append(f"| {name} speed cap (rad/s) | {shown_true} | {shown_est} | {err} |")
    ratio = e.radius_ratio.value
    rows.append(
        f"| wheel radius ratio left/right | {truth.radius_ratio:.3f} | {ratio:.3f} | "
        f"{100 * (ratio / truth.radius_ratio - 1):+.2f}% |"
    )
    rows.append(f"| payload (kg) | {truth.payload_kg:g} | (seen as the track scale: {e.track_scale.value:.2f}) | |")
    if truth.onsets:
        found = "none detected" if cp is None or not cp.detected else cp.describe_onset()
        rows.append(f"| fault onset (s) | {', '.join(f'{t:g}' for t in truth.onsets)} | {found} | |")
    return rows
