"""``mplog bench verdict`` (``verdict_bench``): how often the verdict is right, wrong or inconclusive, by log length.

Seeded logs of the simulated robot under the scripted teleop (the drive ``mplog synth`` records, same
seeds), healthy and with one fault each, at several lengths. Each log is estimated and judged twice:
against the nominal robot description and against a healthy reference log of the same length. A
healthy log's verdict is a false alarm when it names any fault; a faulty log's is a miss when it does not
name its fault, and a confusion when it names another one. Inconclusive verdicts are counted apart:
they are the honest answer where the log cannot tell.

The trajectory is the simulator's pose at 10 Hz with white noise of 1 cm and 0.003 rad (about KISS-ICP's
error in the lab, which ``mplog bench planar`` measures; its errors are correlated over scans, white noise is
not), so the bags' lidar and the lidar odometry are skipped to keep the benchmark's CPU time down (the bench
prints the CPU time it took; most of it is the estimate's bootstrap).
"""

from __future__ import annotations

import pickle
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mplog.bench.record import Measured
from mplog.errors import InputError
from mplog.io.atomic import write_bytes
from mplog.report.degradation import Degradation, DegradationConfig, estimate_degradation
from mplog.report.verdict import Thresholds, Verdict, judge
from mplog.robot import Robot
from mplog.sim.faults import Faults
from mplog.timeseries import Commands, Trajectory
from mplog.world import World

FAULTS: dict[str, tuple[tuple[str, ...], str]] = {
    "left cap 5": (("left_speed_cap=5",), "speed_cap:left"),
    "right cap 3.5": (("right_speed_cap=3.5",), "speed_cap:right"),
    "left tyres 0.93": (("wheel_radius_scale_fl=0.93", "wheel_radius_scale_rl=0.93"), "radius_ratio:left"),
    "payload 15 kg": (("payload_kg=15",), "track_scale:"),
}
"""Fault name: (faults, the finding (kind:side) a right verdict makes). Magnitudes unlike the unit tests'."""
ALLOWED_EXTRA = {"left tyres 0.93": ("speed_gain:",)}
"""A soft tyre also slows the robot: saying so is not a confusion."""
POSE_RATE = 10.0
"""Hz, like a lidar odometry."""
POSE_NOISE = (0.01, 0.003)
"""m and rad of white noise on each pose."""
REFERENCE_SEED = 999


@dataclass(frozen=True)
class Outcome:
    duration: float
    condition: str
    """``healthy`` or a fault's name."""
    seed: int
    baseline: str
    """``nominal`` or ``reference``."""
    verdict: Verdict

    @property
    def found(self) -> set[str]:
        return {f"{f.kind}:{f.side}" for f in self.verdict.findings}

    @property
    def kind(self) -> str:
        """``right``, ``inconclusive``, ``false alarm`` (a healthy log found faulty), ``miss`` (the fault not
        named, and its quantity not reported inconclusive) or ``confusion`` (another fault named)."""
        if self.condition == "healthy":
            if self.found:
                return "false alarm"
            return "inconclusive" if self.verdict.unknowns else "right"
        want = FAULTS[self.condition][1]
        allowed = (want, *ALLOWED_EXTRA.get(self.condition, ()))
        if any(not any(f.startswith(a) for a in allowed) for f in self.found):
            return "confusion"
        if any(f.startswith(want) for f in self.found):
            return "right"
        unsure = {f"{u.kind}:{u.side}" for u in self.verdict.unknowns}
        if any(u.startswith(want) or u.startswith("model:") for u in unsure):
            return "inconclusive"
        if want.startswith("track_scale") and self.baseline == "nominal":
            return "inconclusive"  # the track is only judged against a reference, by design
        return "miss"


def simulate_log(robot: Robot, world: World, duration: float, seed: int, faults: Faults) -> tuple[Trajectory, Commands]:
    """The teleop drive ``mplog synth --seed seed`` records: its commands, and the pose at ``POSE_RATE`` with
    ``POSE_NOISE``."""
    from mplog.sim.dart_robot import SkidSteerSim
    from mplog.sim.synth import CMD_RATE
    from mplog.sim.teleop import ScriptedTeleop

    teleop_seed, noise_seed = np.random.SeedSequence(seed).spawn(2)
    driver = ScriptedTeleop(world, robot, seed=teleop_seed)
    sim = SkidSteerSim(robot, world, faults)
    ticks = round(duration * CMD_RATE)
    cmd = np.zeros((ticks, 3))
    times, poses = [sim.record.t[-1:]], [sim.record.poses[-1:]]
    for k in range(ticks):
        t = k / CMD_RATE
        v, w = driver.command(t, sim.pose)
        chunk = sim.step(v, w, 1.0 / CMD_RATE)
        cmd[k] = (t, v, w)
        times.append(chunk.t[1:])
        poses.append(chunk.poses[1:])
    truth = Trajectory(np.concatenate(times), np.concatenate(poses))
    stamps = np.arange(0.0, truth.t[-1] + 1e-9, 1.0 / POSE_RATE)
    observed = truth.interpolate(stamps)
    rng = np.random.default_rng(noise_seed)
    observed[:, :2] += rng.normal(0.0, POSE_NOISE[0], (len(stamps), 2))
    observed[:, 2] += rng.normal(0.0, POSE_NOISE[1], len(stamps))
    return Trajectory(stamps, observed), Commands(cmd[:, 0], cmd[:, 1], cmd[:, 2])


def conditions(count: int) -> list[tuple[str, int]]:
    """(condition, seed) of ``count`` healthy and ``count`` faulty logs (the faults in turn)."""
    healthy = [("healthy", s) for s in range(count)]
    names = list(FAULTS)
    faulty = [(names[i % len(names)], 100 + i) for i in range(count)]
    return healthy + faulty


def estimates_for(
    workdir: Path,
    robot: Robot,
    world: World,
    duration: float,
    condition: str,
    seed: int,
    config: DegradationConfig,
) -> Degradation | None:
    """The log's estimates, cached in ``workdir`` (None where the log is too short to estimate at all)."""
    from mplog.errors import InputError

    cache = workdir / f"{duration:g}s-{condition.replace(' ', '_')}-{seed}-b{config.bootstrap}.pkl"
    if cache.is_file():
        try:
            return pickle.loads(cache.read_bytes())
        except (pickle.UnpicklingError, AttributeError, TypeError, EOFError):
            pass  # written by another version of mplog: estimate again
    faults = Faults.parse(list(FAULTS[condition][0])) if condition in FAULTS else Faults()
    trajectory, commands = simulate_log(robot, world, duration, seed, faults)
    try:
        estimates: Degradation | None = estimate_degradation(trajectory, commands, robot, config, seed)[0]
    except InputError:
        estimates = None
    write_bytes(cache, pickle.dumps(estimates))
    return estimates


def measure(
    workdir: str | Path,
    robot: Robot,
    world: World,
    durations: tuple[float, ...] = (20.0, 60.0, 200.0),
    count: int = 20,
    config: DegradationConfig | None = None,
    thresholds: Thresholds | None = None,
    on_log: Callable[[str], None] | None = None,
) -> list[Outcome]:
    """Every log's verdict, against the nominal robot and against a healthy reference of its length."""
    workdir = Path(workdir)
    config = config or DegradationConfig()
    say = on_log or (lambda text: None)
    out = []
    for duration in durations:
        reference = estimates_for(workdir, robot, world, duration, "healthy", REFERENCE_SEED, config)
        for condition, seed in conditions(count):
            say(f"{duration:g} s {condition} seed {seed}")
            log = estimates_for(workdir, robot, world, duration, condition, seed, config)
            for baseline, ref in (("nominal", None), ("reference", reference)):
                if log is not None and (baseline == "nominal" or ref is not None):
                    out.append(Outcome(duration, condition, seed, baseline, judge(log, robot, ref, thresholds)))
    return out


KINDS = ("right", "inconclusive", "false alarm", "miss", "confusion")


def rate_table(outcomes: list[Outcome]) -> list[str]:
    """A Markdown table: per length, baseline and healthy/faulty, how many verdicts of each kind."""
    rows = [
        "| log length | baseline | logs | right | inconclusive | false alarm | miss | confusion |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    keys = sorted({(o.duration, o.baseline) for o in outcomes})
    for duration, baseline in keys:
        for group in ("healthy", "faulty"):
            chosen = [
                o
                for o in outcomes
                if o.duration == duration
                and o.baseline == baseline
                and (o.condition == "healthy") == (group == "healthy")
            ]
            counts = [sum(o.kind == k for o in chosen) for k in KINDS]
            cells = " | ".join(str(c) for c in counts)
            rows.append(f"| {duration:g} s | {baseline} | {len(chosen)} {group} | {cells} |")
    return rows


def verdict_bench(
    workdir: Path, robot: Robot, world: World, durations: tuple[float, ...], count: int, bootstrap: int
) -> Measured:
    """``mplog bench verdict``: ``count`` healthy and faulty logs of each length judged (``measure``, estimates
    cached in ``workdir``); the table of verdicts by kind and the CPU time it took."""
    from mplog.progress import task

    if count < 1:
        raise InputError(f"--count {count}: give at least 1")
    start = time.process_time()
    with task("bench verdict (logs)", total=len(durations) * 2 * count) as advance:
        outcomes = measure(
            workdir,
            robot,
            world,
            durations=durations,
            count=count,
            config=DegradationConfig(bootstrap=bootstrap),
            on_log=lambda text: advance(1),
        )
    cpu = time.process_time() - start
    table = rate_table(outcomes)
    lines = [
        "\n".join(table),
        f"faults (in turn): {', '.join(FAULTS)}; references: one healthy log per length; "
        f"{cpu:.0f} s CPU (estimates cached in {workdir})",
    ]
    body = {"durations": list(durations), "count": count, "bootstrap": bootstrap, "cpu_seconds": cpu, "table": table}
    body["verdicts"] = [
        {
            "duration": o.duration,
            "condition": o.condition,
            "seed": o.seed,
            "baseline": o.baseline,
            "kind": o.kind,
            "verdict": o.verdict.to_dict(),
        }
        for o in outcomes
    ]
    return Measured("verdict", 1, lines, body)


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench verdict``: verdicts by kind, over every length and baseline."""
    kinds = [v["kind"] for v in doc["verdicts"]]
    counts = ", ".join(f"{kinds.count(k)} {k}" for k in KINDS)
    lengths = ", ".join(f"{d:g}" for d in doc["durations"])
    text = f"{len(kinds)} verdicts ({doc['count']} healthy and {doc['count']} faulty logs of {lengths} s): {counts}"
    wrong = sorted({v["duration"] for v in doc["verdicts"] if v["kind"] in KINDS[2:]})
    return text + (f"; the wrong ones on {', '.join(f'{d:g}' for d in wrong)} s logs" if wrong else "")
