"""The verdict: which estimates amount to a fault, which the log cannot tell, said in plain words.

Each estimate of a log is compared with a baseline: a healthy reference log's estimates when one is
given, else the nominal robot description (equal wheel radii, speed gain 1, the motors' top speed).
Every quantity ends in one of three states. A *fault* only where the estimate's whole 95% interval
(widened by the reference's own, where there is one) lies beyond the quantity's tolerance; *as the
baseline* only where the whole interval lies within it; *inconclusive* otherwise, and always where the
log lacks the excitation the quantity needs (``Thresholds``: time commanded past a speed, metres driven
straight, radians turned), with what it lacked. A skid steer turns less than a differential drive of
its wheel separation (wheel scrub), so the effective track scale is only judged against a healthy
reference, never against the nominal track.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from mplog.report.degradation import SIDES, Degradation, Estimate, SideResponse
from mplog.robot import Robot


@dataclass(frozen=True)
class Thresholds:
    """When a change is a fault, and how much driving a log needs before it can say either way."""

    radius_ratio: float = 0.02
    """|ratio / baseline - 1| above this is unequal wheel radii."""
    track_scale: float = 0.08
    """|scale / reference - 1| above this is a change in how the robot turns (needs a reference)."""
    speed_gain: float = 0.03
    """|gain / baseline - 1| above this is the robot driving faster or slower than commanded."""
    cap_change: float = 0.10
    """A side that saturates in both logs is unchanged while its caps agree within this fraction; a cap is a
    fault below the motor limit (or, without a cap there, the reference's sustained speed) less this fraction."""
    cleared_speed: float = 0.4
    """A side that does not saturate is called uncapped only once the log rules out caps up to this fraction of
    the motor limit (and up to the reference's sustained speed less ``cap_change``, where there is one)."""
    min_distance: float = 5.0
    """m driven below which the radius ratio and the speed gain are not judged."""
    min_turn_angle: float = 2 * math.pi
    """rad turned (either way) below which the track scale is not judged: one full turn."""
    plausible_radius: float = 0.3
    """An effective wheel radius further than this fraction from the nominal means the drive model does not fit
    the log (it explained something else, such as a cap it could not place, as a wheel size): nothing is judged."""


@dataclass(frozen=True)
class Finding:
    """One fault (or one change against the reference) in plain words."""

    kind: str
    """``speed_cap``, ``radius_ratio``, ``track_scale`` or ``speed_gain``."""
    side: str
    """``left``, ``right``, ``both`` or ``""``."""
    text: str
    value: float
    baseline: float


@dataclass(frozen=True)
class Unknown:
    """A quantity the log cannot judge, and what it lacks."""

    kind: str
    side: str
    text: str


@dataclass(frozen=True)
class Verdict:
    degraded: bool
    sentence: str
    """The verdict for people: one paragraph, faults first, then what cannot be told, then what is fine."""
    findings: tuple[Finding, ...]
    baseline: str
    """What the log was compared with."""
    unknowns: tuple[Unknown, ...] = ()

    @property
    def status(self) -> str:
        """``degraded``, ``inconclusive`` (no fault found, but not everything could be judged) or ``healthy``."""
        return "degraded" if self.degraded else "inconclusive" if self.unknowns else "healthy"

    def to_dict(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "degraded": self.degraded,
            "sentence": self.sentence,
            "baseline": self.baseline,
            "findings": [asdict(f) for f in self.findings],
            "inconclusive": [asdict(u) for u in self.unknowns],
        }


def judge(
    log: Degradation, robot: Robot, reference: Degradation | None = None, thresholds: Thresholds | None = None
) -> Verdict:
    """The verdict on ``log``, against ``reference`` (a healthy log's estimates) or else the nominal ``robot``."""
    th = thresholds or Thresholds()
    findings: list[Finding] = []
    unknowns: list[Unknown] = []
    fine: list[str] = []
    misfit = _misfit(log, th)
    if misfit is not None:
        unknowns.append(Unknown("model", "", misfit))
        return _verdict(findings, unknowns, fine, robot, reference)
    _sides(log, robot, reference, th, findings, unknowns, fine)
    _radius_ratio(log, reference, th, findings, unknowns, fine)
    if reference is not None:
        _track_scale(log, reference, th, findings, unknowns, fine)
    _speed_gain(log, reference, th, findings, unknowns, fine)
    return _verdict(findings, unknowns, fine, robot, reference)


def _verdict(
    findings: list[Finding], unknowns: list[Unknown], fine: list[str], robot: Robot, reference: Degradation | None
) -> Verdict:
    degraded = bool(findings)
    head = "Degraded" if degraded else "Inconclusive" if unknowns else "No degradation found"
    against = "against the healthy reference" if reference is not None else "against the nominal robot description"
    parts = [f.text for f in findings] + [u.text for u in unknowns] + fine
    sentence = f"{head} ({against}): " + "; ".join(parts) + "."
    baseline = "reference log" if reference is not None else f"nominal robot description ({robot.name})"
    return Verdict(degraded, sentence, tuple(findings), baseline, tuple(unknowns))


def _misfit(log: Degradation, th: Thresholds) -> str | None:
    """Why the fitted drive model cannot be trusted on this log, if it cannot."""
    for name in SIDES:
        k = log.side(name).effective_radius.value
        if abs(k / log.nominal_radius - 1.0) > th.plausible_radius:
            return (
                f"cannot judge anything: the drive model does not fit this log (the {name} wheels' effective radius "
                f"came out {k:.3f} m against the nominal {log.nominal_radius:g} m, beyond the plausible "
                f"±{100 * th.plausible_radius:g}%); a longer log, or one with steadier driving, may fit"
            )
    return None


# --- how sure: the change's interval against the tolerance ---------------------------------------


def change_interval(log: Estimate, base: float, reference: Estimate | None = None) -> tuple[float, float, float]:
    """The relative change ``log / base - 1`` and its 95% interval; a reference's own interval widens it (the
    two relative half-widths in quadrature)."""
    change = log.value / base - 1.0
    below = (log.value - log.low) / log.value
    above = (log.high - log.value) / log.value
    if reference is not None:
        below = math.hypot(below, (reference.high - base) / base)
        above = math.hypot(above, (base - reference.low) / base)
    return change, change - (1.0 + change) * below, change + (1.0 + change) * above


def _state(low: float, high: float, tolerance: float) -> str:
    """``fault`` where the interval clears the tolerance, ``same`` where it lies within it, else ``unsure``."""
    if low > tolerance or high < -tolerance:
        return "fault"
    if low >= -tolerance and high <= tolerance:
        return "same"
    return "unsure"


def _straddles(low: float, high: float, tolerance: float) -> str:
    return f"its change {100 * low:+.1f}% to {100 * high:+.1f}% straddles the ±{100 * tolerance:g}% tolerance"


def _lacks_distance(log: Degradation, th: Thresholds) -> str | None:
    if log.distance < th.min_distance:
        return f"only {log.distance:.1f} m driven (needs {th.min_distance:g} m)"
    return None


# --- the quantities ------------------------------------------------------------------------------


def _radius_ratio(
    log: Degradation,
    reference: Degradation | None,
    th: Thresholds,
    findings: list[Finding],
    unknowns: list[Unknown],
    fine: list[str],
) -> None:
    ratio = log.radius_ratio.value
    base = reference.radius_ratio.value if reference is not None else 1.0
    lacking = _lacks_distance(log, th)
    if lacking:
        unknowns.append(Unknown("radius_ratio", "", f"cannot tell whether the wheel radii are equal: {lacking}"))
        return
    change, low, high = change_interval(
        log.radius_ratio, base, reference.radius_ratio if reference is not None else None
    )
    state = _state(low, high, th.radius_ratio)
    if state == "fault":
        smaller, other = ("left", "right") if change < 0 else ("right", "left")
        pct = -change if change < 0 else 1.0 - base / ratio
        text = (
            f"the {smaller} wheels roll on a {100 * pct:.0f}% smaller radius than the {other} "
            f"(left/right ratio {ratio:.3f}{_vs(reference, base, '.3f')}): a soft or worn {smaller} tyre"
        )
        findings.append(Finding("radius_ratio", smaller, text, ratio, base))
    elif state == "same":
        fine.append(f"wheel radii equal within {_within(max(abs(low), abs(high)))}")
    else:
        straddles = _straddles(low, high, th.radius_ratio)
        text = f"cannot tell whether the wheel radii are equal (ratio {ratio:.3f}): {straddles}"
        unknowns.append(Unknown("radius_ratio", "", text))


def _track_scale(
    log: Degradation,
    reference: Degradation,
    th: Thresholds,
    findings: list[Finding],
    unknowns: list[Unknown],
    fine: list[str],
) -> None:
    scale, base = log.track_scale.value, reference.track_scale.value
    if log.turn_angle < th.min_turn_angle:
        text = (
            f"cannot tell whether it turns as the reference: only {log.turn_angle:.0f} rad turned "
            f"(needs {th.min_turn_angle:.0f} rad)"
        )
        unknowns.append(Unknown("track_scale", "", text))
        return
    change, low, high = change_interval(log.track_scale, base, reference.track_scale)
    state = _state(low, high, th.track_scale)
    if state == "fault":
        turns = 1.0 - base / scale
        if change > 0:
            text = (
                f"turns {100 * turns:.0f}% less than the reference for the same command (effective track scale "
                f"{scale:.2f} vs {base:.2f}): the signature of extra load (a payload) or a grippier floor"
            )
        else:
            text = (
                f"turns {100 * -turns:.0f}% more than the reference for the same command (effective track scale "
                f"{scale:.2f} vs {base:.2f}): less wheel scrub, e.g. a lighter load or a slippery floor"
            )
        findings.append(Finding("track_scale", "", text, scale, base))
    elif state == "same":
        fine.append(f"turns as the reference (effective track scale {scale:.2f} vs {base:.2f})")
    else:
        text = (
            f"cannot tell whether it turns as the reference (effective track scale {scale:.2f} vs {base:.2f}): "
            f"{_straddles(low, high, th.track_scale)}"
        )
        unknowns.append(Unknown("track_scale", "", text))


def _speed_gain(
    log: Degradation,
    reference: Degradation | None,
    th: Thresholds,
    findings: list[Finding],
    unknowns: list[Unknown],
    fine: list[str],
) -> None:
    gain = log.speed_gain.value
    base = reference.speed_gain.value if reference is not None else 1.0
    lacking = _lacks_distance(log, th)
    if lacking:
        unknowns.append(Unknown("speed_gain", "", f"cannot tell whether it drives as fast as commanded: {lacking}"))
        return
    change, low, high = change_interval(log.speed_gain, base, reference.speed_gain if reference is not None else None)
    state = _state(low, high, th.speed_gain)
    if state == "fault":
        text = (
            f"drives {100 * abs(change):.0f}% {'slower' if change < 0 else 'faster'} than "
            f"{'the reference' if reference is not None else 'commanded'} below any cap "
            f"(speed gain {gain:.3f}{_vs(reference, base, '.3f')})"
        )
        findings.append(Finding("speed_gain", "", text, gain, base))
    elif state == "unsure":
        text = f"cannot tell whether it drives as fast as commanded (speed gain {gain:.3f}): " + _straddles(
            low, high, th.speed_gain
        )
        unknowns.append(Unknown("speed_gain", "", text))


def _sides(
    log: Degradation,
    robot: Robot,
    reference: Degradation | None,
    th: Thresholds,
    findings: list[Finding],
    unknowns: list[Unknown],
    fine: list[str],
) -> None:
    """The cap findings, what cannot be told about a side, and what is said about the sides that are fine."""
    limited: dict[str, SideResponse] = {}
    for name in SIDES:
        side = log.side(name)
        ref = reference.side(name) if reference is not None else None
        if side.cap is None:
            _uncapped(side, robot, ref, th, unknowns, fine)
            continue
        cap = side.cap
        if ref is not None and ref.cap is not None:
            if abs(cap.value / ref.cap.value - 1.0) <= th.cap_change:
                fine.append(f"{name} side limited to about {cap.value:.1f} rad/s, as in the reference")
                continue
            bound = ref.cap.low
        else:
            bound = robot.max_wheel_speed
        if cap.high < bound * (1.0 - th.cap_change):
            limited[name] = side
        elif cap.low >= bound * (1.0 - th.cap_change):
            fine.append(f"{name} side nominal (saturates at {cap.value:.1f} rad/s, near {bound:.1f})")
        else:
            text = (
                f"cannot tell whether the {name} side is limited: it saturates at {cap.value:.1f} rad/s "
                f"({cap.low:.1f} to {cap.high:.1f}), against {bound:.1f} rad/s less the "
                f"{100 * th.cap_change:g}% tolerance"
            )
            unknowns.append(Unknown("speed_cap", name, text))
    if len(limited) == 2:
        caps = [s.cap.value for s in limited.values() if s.cap is not None]
        rims = [s.cap.value * s.effective_radius.value for s in limited.values() if s.cap is not None]
        text = (
            f"both sides limited to about {sum(caps) / 2:.1f} rad/s ({sum(rims) / 2:.2f} m/s; "
            f"left {caps[0]:.1f}, right {caps[1]:.1f} rad/s): an overloaded or current-limited drive"
        )
        findings.insert(0, Finding("speed_cap", "both", text, sum(caps) / 2, robot.max_wheel_speed))
        return
    for name, side in limited.items():
        assert side.cap is not None
        text = (
            f"{name} side limited to about {side.cap.value:.1f} rad/s "
            f"({side.cap.value * side.effective_radius.value:.2f} m/s): a weak or current-limited {name} motor"
        )
        findings.insert(0, Finding("speed_cap", name, text, side.cap.value, robot.max_wheel_speed))


def _uncapped(
    side: SideResponse,
    robot: Robot,
    ref: SideResponse | None,
    th: Thresholds,
    unknowns: list[Unknown],
    fine: list[str],
) -> None:
    """A side without a cap is uncapped as far as the log commanded it, which must reach the needed speed."""
    needed = th.cleared_speed * robot.max_wheel_speed
    if ref is not None and ref.cap is None:
        needed = max(needed, (1.0 - th.cap_change) * ref.uncapped_to)
    if side.uncapped_to >= needed:
        fine.append(
            f"{side.side} side nominal (no cap up to {side.uncapped_to:.1f} rad/s, followed up to "
            f"{side.max_commanded:.1f})"
        )
        return
    text = (
        f"cannot tell whether the {side.side} side is limited: it was not commanded fast for long enough to rule "
        f"out a cap above {side.uncapped_to:.1f} rad/s (needs {needed:.1f}; it peaked at {side.max_commanded:.1f})"
    )
    unknowns.append(Unknown("speed_cap", side.side, text))


def _vs(reference: Degradation | None, base: float, fmt: str) -> str:
    return f" vs {base:{fmt}} in the reference" if reference is not None else ""


def _within(change: float) -> str:
    """'1%' for changes below 1%, '2%' below 2%, and so on."""
    return f"{int(abs(change) * 100) + 1}%"
