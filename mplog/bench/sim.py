"""How fast the DART simulator runs, and how much its answer depends on the time step.

Behind ``mplog bench sim`` (``sim_bench``) and ``mplog bench friction`` (``friction_bench``): one fixed script of
varied commands (runs at several speeds, arcs both ways, in-place turns, stops, the same played backwards so the
robot stays near its start) is driven at each time step; the run at the chosen step gives the real-time factor, the
smallest step is the reference the others are compared against.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from mplog.bench.record import Measured
from mplog.errors import InputError
from mplog.geometry import wrap_angle
from mplog.progress import task
from mplog.robot import Robot
from mplog.sim.dart_robot import SkidSteerSim
from mplog.sim.faults import Faults
from mplog.sim.record import SimRecord
from mplog.timeseries import Commands
from mplog.world import World

SIM_TARGET_RTF = 50.0
"""Target: the DART part alone runs at least 50 times faster than real time (by CPU time)."""
HEADING_SPREAD_TARGET = 0.02
"""Target: the in-place turn's rate varies by at most 2% of its mean over the compass headings."""

_OUTBOUND = ((0.5, 0.0, 2.0), (0.8, 0.8, 2.0), (0.0, 1.5, 1.5), (1.0, -0.5, 1.5), (0.3, 0.0, 1.0), (0.0, 0.0, 1.0))
"""(v m/s, w rad/s, seconds) segments; the script plays them, then their reverse backwards, then a pause."""


def benchmark_commands(duration: float) -> Commands:
    """The varied command script, repeated to cover ``duration`` seconds."""
    cycle = [*_OUTBOUND, *((-v, -w, d) for v, w, d in reversed(_OUTBOUND[:-1])), (0.0, 0.0, 1.0)]
    t, v, w, now = [], [], [], 0.0
    while now < duration:
        for sv, sw, sd in cycle:
            t.append(now)
            v.append(sv)
            w.append(sw)
            now += sd
    return Commands(np.array(t), np.array(v), np.array(w))


@dataclass(frozen=True)
class StepRun:
    """One run of the script at one time step, compared with the reference (smallest) step."""

    time_step: float
    wall_seconds: float
    real_time_factor: float
    """Simulated over wall-clock seconds: what a user waits, shared with whatever else the machine runs."""
    cpu_seconds: float
    cpu_real_time_factor: float
    """Simulated over this process's CPU seconds: the simulator's own cost, steady under other load."""
    max_position_diff: float
    """Largest distance (m) between this run's and the reference run's base_link, over the run."""
    final_position_diff: float
    max_yaw_diff: float
    """Largest heading difference (rad) from the reference run."""


@dataclass(frozen=True)
class SimBenchmark:
    duration: float
    time_step: float
    reference_step: float
    runs: tuple[StepRun, ...]
    collided: bool
    path_length: float

    @property
    def main(self) -> StepRun:
        """The run at the chosen time step."""
        return next(r for r in self.runs if r.time_step == self.time_step)


def benchmark_sim(
    robot: Robot,
    world: World | None,
    faults: Faults | None = None,
    duration: float = 60.0,
    time_step: float = 0.002,
    compare_steps: tuple[float, ...] = (0.001, 0.002, 0.005),
) -> SimBenchmark:
    """Drive the script for ``duration`` s at each step; time the DART part (building the world excluded)."""
    commands = benchmark_commands(duration)
    steps = sorted({*compare_steps, time_step})
    interval = _common_record_interval(steps)
    records: dict[float, SimRecord] = {}
    walls: dict[float, float] = {}
    cpus: dict[float, float] = {}
    with task("bench sim", total=len(steps) * duration) as advance:
        for dt in steps:
            sim = SkidSteerSim(robot, world, faults, time_step=dt, record_interval=interval)
            wall = cpu = 0.0
            for end in np.append(np.arange(1.0, duration, 1.0), duration):
                began, t0, c0 = sim.time, time.perf_counter(), time.process_time()
                sim.drive(commands, until=float(end))
                wall += time.perf_counter() - t0
                cpu += time.process_time() - c0
                advance(sim.time - began)
            records[dt], walls[dt], cpus[dt] = sim.record, wall, cpu
    reference = records[steps[0]]
    runs = []
    for dt in steps:
        rec = records[dt]
        n = min(len(rec), len(reference))
        gap = np.hypot(*(rec.poses[:n, :2] - reference.poses[:n, :2]).T)
        yaw = np.abs(wrap_angle(rec.poses[:n, 2] - reference.poses[:n, 2]))
        wall, cpu = walls[dt], max(cpus[dt], 1e-9)
        runs.append(
            StepRun(dt, wall, duration / wall, cpu, duration / cpu, float(gap.max()), float(gap[-1]), float(yaw.max()))
        )
    main = records[time_step]
    return SimBenchmark(duration, time_step, steps[0], tuple(runs), main.collided, main.to_trajectory().path_length())


def _common_record_interval(steps: list[float], at_least: float = 0.01) -> float:
    """The shortest multiple of every step (counted in microseconds) that is at least ``at_least``,
    so that runs at different steps are sampled at the same times."""
    micros = [max(1, round(s * 1e6)) for s in steps]
    common = math.lcm(*micros)
    return common * math.ceil(at_least * 1e6 / common) * 1e-6


def sim_bench(
    robot: Robot,
    world: World | None,
    faults: Faults,
    duration: float = 60.0,
    time_step: float = 0.002,
    compare_steps: tuple[float, ...] = (0.001, 0.002, 0.005),
) -> Measured:
    """``mplog bench sim``: ``benchmark_sim``, a line per time step and the real-time factor against its target."""
    result = benchmark_sim(robot, world, faults, duration=duration, time_step=time_step, compare_steps=compare_steps)
    main = result.main
    verdict = "met" if main.cpu_real_time_factor >= SIM_TARGET_RTF else "MISSED"
    lines = [
        f"time step {run.time_step * 1e3:g} ms: {run.real_time_factor:.1f}x real time "
        f"({run.cpu_real_time_factor:.1f}x by CPU time); vs "
        f"{result.reference_step * 1e3:g} ms: max position difference {run.max_position_diff * 100:.2f} cm, "
        f"at the end {run.final_position_diff * 100:.2f} cm, max yaw difference {run.max_yaw_diff:.4f} rad"
        for run in result.runs
    ]
    lines.append(
        f"DART sim: {result.duration:g} s simulated in {main.wall_seconds:.2f} s at a {time_step * 1e3:g} ms step = "
        f"{main.real_time_factor:.1f}x real time by the wall clock, {main.cpu_real_time_factor:.1f}x by CPU time "
        f"(target {SIM_TARGET_RTF:g}x by CPU time: {verdict}); "
        f"path {result.path_length:.1f} m, {'collided' if result.collided else 'no collision'}, "
        f"faults: {faults.describe()}"
    )
    return Measured("sim", 1, lines, {"faults": faults.to_dict(), **asdict(result)})


def in_place_yaw_ratio(robot: Robot, faults: Faults | None = None, w: float = 1.0, seconds: float = 3.0) -> float:
    """Yaw turned on the spot over what the ideal unicycle turns for the same command, from rest."""
    sim = SkidSteerSim(robot, None, faults)
    rec = sim.step(0.0, w, seconds)
    return float(np.unwrap(rec.poses[:, 2])[-1] / (w * seconds))


def start_acceleration(robot: Robot, faults: Faults | None = None, v: float = 1.0) -> float:
    """Mean acceleration (m/s^2) from rest to 90% of a forward command ``v``, from a 2 ms record."""
    sim = SkidSteerSim(robot, None, faults, record_interval=0.002)
    rec = sim.step(v, 0.0, 1.0)
    speed = np.diff(rec.poses[:, 0]) / np.diff(rec.t)
    reached = np.flatnonzero(speed >= 0.9 * v)
    return float(0.9 * v / rec.t[1 + reached[0]]) if reached.size else float("nan")


_SWEEP_TIME_LIMIT = 60.0
"""Seconds a heading sweep may take before the robot is deemed not to turn."""


def heading_sweep(
    robot: Robot,
    headings_deg: tuple[float, ...],
    faults: Faults | None = None,
    w: float = 1.0,
    settle: float = 1.0,
) -> list[float]:
    """Yaw rate over the commanded ``w`` (rad/s) of a steady turn on the spot as it passes each heading.

    One turn from heading 0, timed after ``settle`` seconds until it has passed every heading once; the
    rate at a heading is the heading change over the 0.1 s around the moment it was passed. On a floor with
    no preferred direction every heading gives the same ratio.
    """
    sim = SkidSteerSim(robot, None, faults)
    sim.step(0.0, w, settle)
    start = sim.record.poses[-1, 2]
    targets = [math.radians(h) for h in headings_deg]
    # The first pass of every heading after settling, counted in the direction of the turn.
    ahead = [(t - start) % (2.0 * math.pi) if w > 0 else (start - t) % (2.0 * math.pi) for t in targets]

    def swept() -> tuple[np.ndarray, np.ndarray]:
        rec = sim.record
        after = rec.t >= settle
        return rec.t[after], np.abs(np.unwrap(rec.poses[after, 2]) - rec.poses[after, 2][0])

    while swept()[1][-1] < max(ahead) + 0.2:
        if sim.time > _SWEEP_TIME_LIMIT:
            raise InputError(f"heading sweep: the robot does not turn on the spot at w={w:g} rad/s")
        sim.step(0.0, w, 0.5)
    t, turned = swept()
    ratios = []
    for a in ahead:
        passed = float(np.interp(a, turned, t))
        before, later = np.interp([passed - 0.05, passed + 0.05], t, turned)
        ratios.append(float((later - before) / 0.1 / abs(w)))
    return ratios


@dataclass(frozen=True)
class FrictionRow:
    friction: float
    yaw_ratio: float
    yaw_ratio_payload: float
    acceleration: float
    acceleration_payload: float


def friction_sweep(
    robot: Robot, frictions: tuple[float, ...], payload_kg: float = 10.0, base: Faults | None = None
) -> list[FrictionRow]:
    """In-place yaw ratio and start acceleration, healthy and with a payload, at each friction coefficient."""
    base = base or Faults()
    rows = []
    with task("bench friction", total=len(frictions)) as advance:
        for mu in frictions:
            plain, loaded = replace(base, friction=mu), replace(base, friction=mu, payload_kg=payload_kg)
            rows.append(
                FrictionRow(
                    mu,
                    in_place_yaw_ratio(robot, plain),
                    in_place_yaw_ratio(robot, loaded),
                    start_acceleration(robot, plain),
                    start_acceleration(robot, loaded),
                )
            )
            advance()
    return rows


def friction_bench(
    robot: Robot, frictions: tuple[float, ...], payload_kg: float, faults: Faults, headings: tuple[float, ...]
) -> Measured:
    """``mplog bench friction``: how friction changes an in-place turn and a start from rest, healthy and loaded,
    and the turn's rate over the compass headings (``friction_sweep``, ``heading_sweep``)."""
    rows = friction_sweep(robot, frictions, payload_kg, faults)
    loaded = f"+{payload_kg:g} kg"
    lines = [f"{'friction':>8} {'yaw ratio':>9} {loaded:>9} {'accel m/s2':>10} {loaded:>9}"]
    lines += [
        f"{r.friction:8.2f} {r.yaw_ratio:9.3f} {r.yaw_ratio_payload:9.3f} "
        f"{r.acceleration:10.2f} {r.acceleration_payload:9.2f}"
        for r in rows
    ]
    lines.append(f"friction sweep: {len(rows)} coefficients, in-place turn at 1 rad/s for 3 s, start to 1 m/s")
    ratios = heading_sweep(robot, headings, faults)
    mean = sum(ratios) / len(ratios)
    lines.append(f"{'heading':>8} {'yaw ratio':>9} {'vs mean':>8}")
    lines += [
        f"{angle:7g}° {ratio:9.4f} {100.0 * (ratio / mean - 1.0):+7.2f}%"
        for angle, ratio in zip(headings, ratios, strict=True)
    ]
    spread = (max(ratios) - min(ratios)) / mean
    verdict = "met" if spread <= HEADING_SPREAD_TARGET else "MISSED"
    lines.append(
        f"heading sweep: steady turn on the spot at 1 rad/s, friction {faults.friction:g}; "
        f"spread {100 * spread:.2f}% of the mean {mean:.4f} (target <= {100 * HEADING_SPREAD_TARGET:g}%: {verdict})"
    )
    body = {"payload_kg": payload_kg, "faults": faults.to_dict(), "frictions": [asdict(r) for r in rows]}
    return Measured("friction", 1, lines, {**body, "headings": list(headings), "yaw_ratios": ratios})


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench sim`` on the benchmarks page."""
    main = next(r for r in doc["runs"] if r["time_step"] == doc["time_step"])
    drift = ", ".join(
        f"{r['time_step'] * 1e3:g} ms {100 * r['max_position_diff']:.2f} cm"
        for r in doc["runs"]
        if r["time_step"] != doc["reference_step"]
    )
    return (
        f"{main['cpu_real_time_factor']:.1f}x by CPU time ({main['real_time_factor']:.1f}x by the wall clock) at "
        f"{main['time_step'] * 1e3:g} ms; largest drift from {doc['reference_step'] * 1e3:g} ms: {drift}"
    )


def friction_headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench friction``: the heading sweep's spread, the friction sweep's range."""
    ratios = doc["yaw_ratios"]
    mean = sum(ratios) / len(ratios)
    rows = doc["frictions"]
    turn = [r["yaw_ratio"] for r in rows]
    start = [r["acceleration"] for r in rows]
    spread = (max(ratios) - min(ratios)) / mean
    return (
        f"in-place yaw ratio {mean:.4f} over {len(ratios)} headings, spread {100 * spread:.2f}%; friction "
        f"{rows[0]['friction']:g} to {rows[-1]['friction']:g}: yaw ratio {min(turn):.3f} to {max(turn):.3f}, "
        f"start {min(start):.2f} to {max(start):.2f} m/s2"
    )
