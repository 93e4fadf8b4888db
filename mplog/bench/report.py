"""``mplog bench report`` (``report_bench``): the degradation estimates against the truth on synthesized logs with
known faults.

The check, end to end: synthesize a healthy reference and one log per fault (left cap 5,
right cap 5, both 5, left tyres 0.9, a 10 kg payload) and a second healthy log, each its own seed;
extract each (KISS-ICP on the simulated VLP-16); estimate; judge against the reference; compare with
the truth each bag carries. A log passes when its verdict names its fault (and only it), its caps are
within 10% of the truth and its radius ratio within 2%; the second healthy log passes when the
verdict finds no degradation. More healthy logs (``healthy_extra``) show the spread of each estimate
over healthy seeds, which is what the verdict's thresholds stand on.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mplog.bench.record import Measured
from mplog.report.degradation import Degradation, DegradationConfig, Estimate, estimate_degradation
from mplog.report.inputs import LogData
from mplog.report.logs import load_log
from mplog.report.truth import TruthValues
from mplog.report.verdict import Thresholds, Verdict, judge
from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.sim.lidar import Vlp16
from mplog.sim.synth import SynthSettings, synthesize
from mplog.world import World

CAP_TOLERANCE = 0.10
RATIO_TOLERANCE = 0.02
"""The accuracy targets: caps within 10% of the truth (rad/s), the radius ratio within 2%."""

CASES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "left cap 5": (("left_speed_cap=5",), ("speed_cap:left",)),
    "right cap 5": (("right_speed_cap=5",), ("speed_cap:right",)),
    "both caps 5": (("left_speed_cap=5", "right_speed_cap=5"), ("speed_cap:both",)),
    "left radius 0.9": (("wheel_radius_scale_fl=0.9", "wheel_radius_scale_rl=0.9"), ("radius_ratio:left",)),
    "payload 10 kg": (("payload_kg=10",), ("track_scale:",)),
    "healthy": ((), ()),
}
"""Case name: (faults, the findings (kind:side) its verdict must make, and no others). A soft tyre may also
slow the robot (speed_gain), which the verdict is allowed to say."""
ALLOWED_EXTRA = {"left radius 0.9": ("speed_gain:",)}


@dataclass
class CaseResult:
    name: str
    seed: int
    faults: str
    truth: TruthValues
    estimates: Degradation
    verdict: Verdict
    expected: tuple[str, ...]
    problems: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return not self.problems


@dataclass
class Validation:
    reference: Degradation
    cases: list[CaseResult]
    healthy: list[tuple[int, Degradation]]
    """Every healthy log's estimates (the reference first), by seed: the spread behind the thresholds."""


def validate(
    workdir: str | Path,
    robot: Robot,
    world: World,
    duration: float = 200.0,
    seed: int = 0,
    azimuth_step: float = 0.4,
    healthy_extra: int = 0,
    keep_bags: bool = False,
    reuse: bool = False,
    config: DegradationConfig | None = None,
    thresholds: Thresholds | None = None,
    on_case: Callable[[str], None] | None = None,
) -> Validation:
    """Run every case (and ``healthy_extra`` more healthy logs) in ``workdir``; seeds ``seed``, ``seed + 1``, ...

    ``reuse`` takes the extractions a previous run left in ``workdir`` instead of synthesizing again (the
    caller vouches that they were made with the same settings)."""
    workdir = Path(workdir)
    config = config or DegradationConfig()
    say = on_case or (lambda text: None)

    def make(name: str, faults: tuple[str, ...], case_seed: int) -> LogData:
        slug = name.replace(" ", "_")
        bag = workdir / f"{slug}.mcap"
        folder = workdir / f"{slug}-extract"
        if not (reuse and (folder / "source.json").is_file()):
            say(f"synthesize {name} (seed {case_seed})")
            settings = SynthSettings(
                world=world,
                robot=robot,
                duration=duration,
                seed=case_seed,
                faults=Faults.parse(list(faults)),
                lidar=Vlp16(azimuth_step_deg=azimuth_step),
            )
            synthesize(settings, bag)
            say(f"extract {name}")
        log = load_log(bag, folder, name=name) if bag.exists() else load_log(folder, folder, name=name)
        if not keep_bags:
            bag.unlink(missing_ok=True)
        return log

    def estimate(log: LogData) -> Degradation:
        return estimate_degradation(log.trajectory, log.commands, robot, config, seed, log.smoothing, log.pitch)[0]

    reference = estimate(make("reference", (), seed))
    healthy = [(seed, reference)]
    cases = []
    for i, (name, (faults, expected)) in enumerate(CASES.items(), start=1):
        log = make(name, faults, seed + i)
        estimates = estimate(log)
        verdict = judge(estimates, robot, reference, thresholds)
        assert log.truth is not None, "synthesized bags carry their truth"
        truth = TruthValues.from_truth(log.truth, robot.max_wheel_speed)
        result = CaseResult(name, seed + i, truth.faults, truth, estimates, verdict, expected)
        result.problems = _problems(result)
        cases.append(result)
        say(f"{name}: {'pass' if result.passed else 'FAIL: ' + '; '.join(result.problems)}")
        if not faults:
            healthy.append((seed + i, estimates))
    for k in range(healthy_extra):
        extra_seed = seed + len(CASES) + 1 + k
        healthy.append((extra_seed, estimate(make(f"healthy {extra_seed}", (), extra_seed))))
    return Validation(reference, cases, healthy)


def _problems(case: CaseResult) -> list[str]:
    """What keeps a case from passing."""
    problems = []
    found = {f"{f.kind}:{f.side}" for f in case.verdict.findings}
    for want in case.expected:
        if not any(f.startswith(want) for f in found):
            problems.append(f"the verdict does not name {want.rstrip(':')}")
    allowed = case.expected + ALLOWED_EXTRA.get(case.name, ())
    extra = sorted(f for f in found if not any(f.startswith(a) for a in allowed))
    if extra:
        problems.append(f"the verdict also names {', '.join(extra)}")
    for side, true_cap in (("left", case.truth.left_cap), ("right", case.truth.right_cap)):
        est = case.estimates.side(side).cap
        if true_cap is not None and (est is None or abs(est.value / true_cap - 1.0) > CAP_TOLERANCE):
            problems.append(f"{side} cap {'not found' if est is None else f'{est.value:.2f}'} vs {true_cap:g} rad/s")
    ratio = case.estimates.radius_ratio.value
    if abs(ratio / case.truth.radius_ratio - 1.0) > RATIO_TOLERANCE:
        problems.append(f"radius ratio {ratio:.3f} vs {case.truth.radius_ratio:.3f}")
    return problems


def case_lines(cases: Sequence[CaseResult]) -> list[str]:
    """A fixed-width table of each case's estimates beside its truth, then its verdict and what failed."""
    lines = [
        f"{'case':16} {'cap L est (truth)':28} {'cap R est (truth)':28} {'ratio est (truth)':22} track  gain   result"
    ]
    for c in cases:
        e, t = c.estimates, c.truth
        ratio_error = 100 * (e.radius_ratio.value / t.radius_ratio - 1)
        lines.append(
            f"{c.name:16} {_cap(e.left.cap) + ' (' + _true_cap(t.left_cap) + ')':28} "
            f"{_cap(e.right.cap) + ' (' + _true_cap(t.right_cap) + ')':28} "
            f"{e.radius_ratio.value:.3f} ({t.radius_ratio:.3f}) {ratio_error:+5.1f}%"
            f"  {e.track_scale.value:.3f}  {e.speed_gain.value:.3f}  {'pass' if c.passed else 'FAIL'}"
        )
        lines.append(f"    verdict: {c.verdict.sentence}")
        lines += [f"    problem: {problem}" for problem in c.problems]
    return lines


def _cap(estimate: Estimate | None) -> str:
    return "none" if estimate is None else f"{estimate.value:.2f} [{estimate.low:.2f}, {estimate.high:.2f}]"


def _true_cap(cap: float | None) -> str:
    return "none" if cap is None else f"{cap:g}"


def healthy_spread_lines(healthy: Sequence[tuple[int, Degradation]], thresholds: Thresholds) -> list[str]:
    """How far the estimates move between healthy logs: the margin the verdict's thresholds must leave."""
    lines = [f"healthy logs (seeds {', '.join(str(s) for s, _ in healthy)}): spread of the estimates"]
    quantities: tuple[tuple[str, Callable[[Degradation], float], float], ...] = (
        ("radius ratio", lambda d: d.radius_ratio.value, thresholds.radius_ratio),
        ("track scale", lambda d: d.track_scale.value, thresholds.track_scale),
        ("speed gain", lambda d: d.speed_gain.value, thresholds.speed_gain),
    )
    for label, get, tol in quantities:
        values = np.array([get(d) for _, d in healthy])
        spread = values.max() / values.min() - 1.0
        lines.append(
            f"    {label:13} {values.min():.4f} to {values.max():.4f}: largest healthy-to-healthy change "
            f"{100 * spread:.2f}% (threshold {100 * tol:g}%)"
        )
    saturated = sum(d.left.saturated + d.right.saturated for _, d in healthy)
    lines.append(f"    saturation found on {saturated} of {2 * len(healthy)} healthy sides")
    return lines


def validation_doc(
    result: Validation, duration: float, azimuth_step: float, seed: int, wall_seconds: float
) -> dict[str, Any]:
    """The body of ``mplog.bench_report``: the settings, every case and every healthy log's estimates."""
    return {
        "duration": duration,
        "azimuth_step": azimuth_step,
        "seed": seed,
        "wall_seconds": wall_seconds,
        "cases": [
            {
                "name": c.name,
                "seed": c.seed,
                "truth": c.truth.to_dict(),
                "estimates": c.estimates.to_dict(),
                "verdict": c.verdict.to_dict(),
                "problems": c.problems,
            }
            for c in result.cases
        ],
        "healthy": [{"seed": s, "estimates": d.to_dict()} for s, d in result.healthy],
    }


def report_bench(
    workdir: Path,
    robot: Robot,
    world: World,
    *,
    duration: float,
    seed: int,
    azimuth_step: float,
    healthy: int,
    keep_bags: bool,
    reuse: bool,
) -> Measured:
    """``mplog bench report``: ``validate`` with a line on stderr per step and a progress bar over the logs; the
    cases' table, the healthy spread and how many cases pass."""
    from rich.console import Console

    from mplog.progress import task

    err = Console(stderr=True, highlight=False, soft_wrap=True)
    start = time.perf_counter()
    with task("bench report (logs)", total=1 + len(CASES) + healthy) as advance:

        def on_case(text: str) -> None:
            err.print(f"bench report: {text}")
            if text.endswith("pass") or "FAIL" in text:
                advance(1)

        result = validate(
            workdir, robot, world, duration=duration, seed=seed, azimuth_step=azimuth_step, healthy_extra=healthy,
            keep_bags=keep_bags, reuse=reuse, on_case=on_case,
        )  # fmt: skip
    wall = time.perf_counter() - start
    passed = sum(c.passed for c in result.cases)
    lines = [*case_lines(result.cases), *healthy_spread_lines(result.healthy, Thresholds())]
    lines.append(
        f"bench report: {passed}/{len(result.cases)} cases pass (verdict names the fault, caps within "
        f"{100 * CAP_TOLERANCE:g}%, radius ratio within {100 * RATIO_TOLERANCE:g}%); {duration:g} s logs at "
        f"{azimuth_step:g} deg azimuth, {wall:.0f} s wall"
    )
    return Measured("report", 1, lines, validation_doc(result, duration, azimuth_step, seed, wall))


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench report``: cases passed, the worst cap and radius ratio errors."""
    caps, ratios = [], []
    for c in doc["cases"]:
        truth, est = c["truth"], c["estimates"]
        ratios.append(est["radius_ratio"]["value"] / truth["radius_ratio"] - 1.0)
        for side in ("left", "right"):
            cap, true_cap = est[side]["cap"], truth[f"{side}_cap"]
            if cap is not None and true_cap is not None:
                caps.append(cap["value"] / true_cap - 1.0)
    passed = sum(not c["problems"] for c in doc["cases"])
    failed = ", ".join(f"{c['name']}: {'; '.join(c['problems'])}" for c in doc["cases"] if c["problems"])
    worst_cap = f"{100 * max(caps, key=abs):+.1f}%" if caps else "none estimated"
    text = (
        f"{passed}/{len(doc['cases'])} cases pass; cap error at worst {worst_cap}, radius ratio "
        f"{100 * max(ratios, key=abs):+.1f}% ({doc['duration']:g} s logs)"
    )
    return text + (f"; failing: {failed}" if failed else "")
