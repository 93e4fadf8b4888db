"""The verdict: which estimates amount to a fault, said in plain words.

Each estimate of a log is compared with a baseline: a healthy reference log's estimates when one is
given, else the nominal robot description (equal wheel radii, speed gain 1, the motors' top speed).
A change counts as a fault only beyond a named tolerance, set from the spread of the same estimate
over healthy simulated logs (``Thresholds``; README, "mplog report"). A skid steer turns less than a
differential drive of its wheel separation (wheel scrub), so the effective track scale is only judged
against a healthy reference, never against the nominal track.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from mplog.report.degradation import SIDES, Degradation, SideResponse
from mplog.robot import Robot


@dataclass(frozen=True)
class Thresholds:
    """When a change is a fault. Measured spreads are in the README ("mplog report", "How the thresholds were set")."""

    radius_ratio: float = 0.02
    """|ratio / baseline - 1| above this is unequal wheel radii."""
    track_scale: float = 0.08
    """|scale / reference - 1| above this is a change in how the robot turns (needs a reference)."""
    speed_gain: float = 0.03
    """|gain / baseline - 1| above this is the robot driving faster or slower than commanded."""
    cap_change: float = 0.10
    """A side that saturates in both logs is unchanged while its caps agree within this fraction."""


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
class Verdict:
    degraded: bool
    sentence: str
    """The verdict for people: one paragraph, faults first."""
    findings: tuple[Finding, ...]
    baseline: str
    """What the log was compared with."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "degraded": self.degraded,
            "sentence": self.sentence,
            "baseline": self.baseline,
            "findings": [asdict(f) for f in self.findings],
        }


def judge(
    log: Degradation, robot: Robot, reference: Degradation | None = None, thresholds: Thresholds | None = None
) -> Verdict:
    """The verdict on ``log``, against ``reference`` (a healthy log's estimates) or else the nominal ``robot``."""
    th = thresholds or Thresholds()
    findings, fine = _sides(log, robot, reference, th)

    base_ratio = reference.radius_ratio.value if reference is not None else 1.0
    ratio = log.radius_ratio.value
    change = ratio / base_ratio - 1.0
    if abs(change) > th.radius_ratio:
        smaller, other = ("left", "right") if change < 0 else ("right", "left")
        pct = -change if change < 0 else 1.0 - base_ratio / ratio
        text = (
            f"the {smaller} wheels roll on a {100 * pct:.0f}% smaller radius than the {other} "
            f"(left/right ratio {ratio:.3f}{_vs(reference, base_ratio, '.3f')}): a soft or worn {smaller} tyre"
        )
        findings.append(Finding("radius_ratio", smaller, text, ratio, base_ratio))
    else:
        fine.append(f"wheel radii equal within {_within(change)}")

    if reference is not None:
        scale, base_scale = log.track_scale.value, reference.track_scale.value
        change = scale / base_scale - 1.0
        if abs(change) > th.track_scale:
            turns = 1.0 - base_scale / scale
            if change > 0:
                text = (
                    f"turns {100 * turns:.0f}% less than the reference for the same command (effective track scale "
                    f"{scale:.2f} vs {base_scale:.2f}): the signature of extra load (a payload) or a grippier floor"
                )
            else:
                text = (
                    f"turns {100 * -turns:.0f}% more than the reference for the same command (effective track scale "
                    f"{scale:.2f} vs {base_scale:.2f}): less wheel scrub, e.g. a lighter load or a slippery floor"
                )
            findings.append(Finding("track_scale", "", text, scale, base_scale))
        else:
            fine.append(f"turns as the reference (effective track scale {scale:.2f} vs {base_scale:.2f})")

    gain = log.speed_gain.value
    base_gain = reference.speed_gain.value if reference is not None else 1.0
    change = gain / base_gain - 1.0
    if abs(change) > th.speed_gain:
        text = (
            f"drives {100 * abs(change):.0f}% {'slower' if change < 0 else 'faster'} than "
            f"{'the reference' if reference is not None else 'commanded'} below any cap "
            f"(speed gain {gain:.3f}{_vs(reference, base_gain, '.3f')})"
        )
        findings.append(Finding("speed_gain", "", text, gain, base_gain))

    degraded = bool(findings)
    head = "Degraded" if degraded else "No degradation found"
    against = "against the healthy reference" if reference is not None else "against the nominal robot description"
    sentence = f"{head} ({against}): " + "; ".join([f.text for f in findings] + fine) + "."
    baseline = "reference log" if reference is not None else f"nominal robot description ({robot.name})"
    return Verdict(degraded, sentence, tuple(findings), baseline)


def _sides(
    log: Degradation, robot: Robot, reference: Degradation | None, th: Thresholds
) -> tuple[list[Finding], list[str]]:
    """The cap findings, and what the verdict says about the sides that are not limited."""
    limited: dict[str, SideResponse] = {}
    notes: dict[str, str] = {}
    for name in SIDES:
        side = log.side(name)
        ref = reference.side(name) if reference is not None else None
        if side.cap is None:
            notes[name] = "nominal"
            continue
        if ref is not None and ref.cap is not None and abs(side.cap.value / ref.cap.value - 1.0) <= th.cap_change:
            notes[name] = f"limited to about {side.cap.value:.1f} rad/s, as in the reference"
            continue
        if side.cap.value >= robot.max_wheel_speed * (1.0 - th.cap_change):
            notes[name] = "nominal"
            continue
        limited[name] = side
    findings = []
    fine = []
    if len(limited) == 2:
        caps = [s.cap.value for s in limited.values() if s.cap is not None]
        rims = [s.cap.value * s.effective_radius.value for s in limited.values() if s.cap is not None]
        text = (
            f"both sides limited to about {sum(caps) / 2:.1f} rad/s ({sum(rims) / 2:.2f} m/s; "
            f"left {caps[0]:.1f}, right {caps[1]:.1f} rad/s): an overloaded or current-limited drive"
        )
        findings.append(Finding("speed_cap", "both", text, sum(caps) / 2, robot.max_wheel_speed))
    else:
        for name, side in limited.items():
            assert side.cap is not None
            text = (
                f"{name} side limited to about {side.cap.value:.1f} rad/s "
                f"({side.cap.value * side.effective_radius.value:.2f} m/s): a weak or current-limited {name} motor"
            )
            findings.append(Finding("speed_cap", name, text, side.cap.value, robot.max_wheel_speed))
    for name in SIDES:
        if name in notes:
            side = log.side(name)
            note = notes[name]
            if note == "nominal":
                note = f"nominal (followed commands up to {side.max_commanded:.1f} rad/s)"
            fine.append(f"{name} side {note}")
    return findings, fine


def _vs(reference: Degradation | None, base: float, fmt: str) -> str:
    return f" vs {base:{fmt}} in the reference" if reference is not None else ""


def _within(change: float) -> str:
    """'1%' for changes below 1%, '2%' below 2%, and so on."""
    return f"{int(abs(change) * 100) + 1}%"
