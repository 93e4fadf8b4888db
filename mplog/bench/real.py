"""``mplog bench real``: extraction on recordings of real robots, the lidar held against the wheel odometry.

For every recording in a folder that has both a lidar and wheel odometry, ``mplog extract`` runs with its
defaults (timed, with its primitives per 10 s of motion and the scans it used), then with the lidar alone
(``--localization kiss-icp``) and fused (``--localization fused``); each trajectory's path length and turning
are given as ratios to the odometry's, with its SE(2)-aligned ATE against the odometry. Then every planar
matcher (``mplog.odometry.scan_matchers``), lidar-only and fused, with the kinematic constraint left out once
and the deskewing of the fused one: the comparison that chose ``mplog.odometry.planar.DEFAULT_MATCHER``. The
wheel odometry is a reference, not the truth: where the two part, the notes of each run say which to believe.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from mplog.bench.record import Measured
from mplog.errors import MplogError
from mplog.extraction import ExtractOptions, extract
from mplog.io.bag import BAG_SUFFIXES, open_bag, resolve_bag_path
from mplog.io.messages import LASER_SCAN
from mplog.io.topics import choose_odometry_topic, choose_scan_topic
from mplog.odometry.planar import DEFAULT_MATCHER, PlanarConfig
from mplog.odometry.scan_matchers import MATCHERS
from mplog.progress import task

PATH_TARGET = 0.15
"""The lidar alone: path length within 15% of the odometry's."""
TURN_TARGET = 0.05
"""The lidar alone: turning within 5% of the odometry's."""
FUSED_ATE_TARGET = 0.10
"""Metres: the fused trajectory's ATE against the odometry."""
SECONDS_TARGET = 5.0
"""Seconds of extract for a one-minute 2D log."""


def recordings(folder: Path) -> list[Path]:
    """The bags in ``folder``: bag files, rosbag2 folders and the bag files of other folders, one level down."""
    found = []
    for entry in sorted(folder.iterdir()):
        if entry.is_file() and entry.suffix in BAG_SUFFIXES:
            found.append(entry)
        elif entry.is_dir():
            try:
                found.append(resolve_bag_path(entry))
            except MplogError:
                found.extend(sorted(entry.glob("*.bag")))
    return found


@dataclass(frozen=True)
class Run:
    label: str
    localization: str
    planar: PlanarConfig = field(default_factory=PlanarConfig)


def runs(planar_lidar: bool) -> list[Run]:
    """The extractions of one recording: the defaults, the two sources, and (planar) every matcher and ablation."""
    out = [Run("defaults", "auto"), Run("lidar only", "kiss-icp"), Run("fused", "fused")]
    if not planar_lidar:
        return out
    for matcher in MATCHERS:
        for mode, localization in (("lidar", "kiss-icp"), ("fused", "fused")):
            out.append(Run(f"{matcher}, {mode}", localization, PlanarConfig(matcher=matcher)))
    fused = DEFAULT_MATCHER["fused"]
    out.append(Run(f"{fused}, fused, no deskew", "fused", PlanarConfig(matcher=fused, deskew=False)))
    for mode, localization in (("lidar", "kiss-icp"), ("fused", "fused")):
        matcher = DEFAULT_MATCHER[mode]
        out.append(
            Run(f"{matcher}, {mode}, no kinematic", localization, PlanarConfig(matcher=matcher, kinematic=False))
        )
    return out


def measure(bag: Path, run: Run) -> dict[str, Any]:
    """One extraction of ``bag``: the figures of the issue's table, or the one-line error that refused it."""
    start = time.perf_counter()
    try:
        result = extract(bag, replace(ExtractOptions(localization=run.localization), planar=run.planar))
    except MplogError as exc:
        return {"run": run.label, "refused": " ".join(str(exc).split())}
    seconds = time.perf_counter() - start
    s = result.summary
    choice = s["localization_choice"]
    against = choice.get("against_wheel_odometry") or {}
    moving = float(s.get("primitives", {}).get("moving_seconds") or 0.0)
    count = len(result.primitives or [])
    return {
        "run": run.label,
        "localization": s["localization"],
        "matcher": choice.get("planar_matcher"),
        "path_ratio": against.get("path_length_ratio"),
        "turning_ratio": against.get("turning_ratio"),
        "ate_cm": None if against.get("ate_m") is None else 100.0 * against["ate_m"],
        "scans_used": s["scans"].get("registered", s["scans"]["read"]),
        "scans_in_log": s["topics"]["scans"]["messages"] if s["topics"]["scans"] else 0,
        "primitives": count,
        "moving_seconds": moving,
        "primitives_per_10s": 10.0 * count / moving if moving > 0 else None,
        "bag_seconds": s["bag_duration"],
        "wall_seconds": seconds,
        "notes": list(result.notes),
    }


def benchmark_recording(bag: Path, name: str) -> dict[str, Any]:
    """Every run of one recording (``name``: its path in the folder), or why it was left out."""
    with open_bag(bag) as opened:
        scans, odometry = choose_scan_topic(opened), choose_odometry_topic(opened)
    doc: dict[str, Any] = {"recording": name}
    if scans is None or odometry is None:
        doc["left_out"] = "no lidar" if scans is None else "no wheel odometry"
        return doc
    doc.update(scan_topic=scans.topic.name, odometry_topic=odometry.topic.name)
    planned = runs(scans.topic.msgtype == LASER_SCAN)
    with task(f"bench real: {name}", len(planned)) as advance:
        doc["runs"] = []
        for run in planned:
            doc["runs"].append(measure(bag, run))
            advance()
    return doc


def benchmark_real(folder: Path) -> list[dict[str, Any]]:
    """Every recording of ``folder``; one that cannot be opened says so instead of stopping the rest."""
    out = []
    for bag in recordings(folder):
        name = str(bag.relative_to(folder))
        try:
            out.append(benchmark_recording(bag, name))
        except MplogError as exc:
            out.append({"recording": name, "left_out": " ".join(str(exc).split())})
    return out


def run_of(recording: dict[str, Any], label: str) -> dict[str, Any] | None:
    return next((r for r in recording.get("runs", []) if r["run"] == label), None)


def verdicts(recording: dict[str, Any]) -> dict[str, bool]:
    """The issue's targets on one recording (each met or not)."""
    lidar, fused, defaults = (run_of(recording, label) or {} for label in ("lidar only", "fused", "defaults"))

    def within(value: float | None, tolerance: float) -> bool:
        return value is not None and abs(value - 1.0) <= tolerance

    minute = defaults.get("wall_seconds", float("inf")) * 60.0 / max(defaults.get("bag_seconds") or 60.0, 1e-9)
    return {
        "defaults refuse nothing": "refused" not in defaults,
        "lidar-only path within 15%": within(lidar.get("path_ratio"), PATH_TARGET),
        "lidar-only turning within 5%": within(lidar.get("turning_ratio"), TURN_TARGET),
        "fused ATE <= 10 cm": (fused.get("ate_cm") or float("inf")) <= 100.0 * FUSED_ATE_TARGET,
        "extract <= 5 s a minute": minute <= SECONDS_TARGET,
    }


def row(r: dict[str, Any]) -> str:
    """One run as a line of text."""
    if "refused" in r:
        return f"{r['run']}: refused ({r['refused']})"

    def fmt(value: float | None, spec: str) -> str:
        return "-" if value is None else format(value, spec)

    return (
        f"{r['run']}: {r['localization']}{' (' + r['matcher'] + ')' if r['matcher'] else ''}; path "
        f"{fmt(r['path_ratio'], '.3f')}, turning {fmt(r['turning_ratio'], '.3f')} x odometry, ATE "
        f"{fmt(r['ate_cm'], '.1f')} cm; scans {r['scans_used']}/{r['scans_in_log']}; {r['primitives']} primitives "
        f"({fmt(r['primitives_per_10s'], '.2f')} per 10 s of motion); {r['wall_seconds']:.2f} s"
    )


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench real``: the lidar alone and fused on each recording."""
    cells = []
    for rec in doc["recordings"]:
        lidar, fused = run_of(rec, "lidar only"), run_of(rec, "fused")
        if lidar is None or fused is None or "refused" in lidar or "refused" in fused:
            continue
        cells.append(
            f"{rec['recording']}: lidar path {lidar['path_ratio']:.2f}, turning {lidar['turning_ratio']:.2f} x "
            f"odometry; fused ATE {fused['ate_cm']:.1f} cm"
        )
    return "; ".join(cells) or "no recording with a lidar and wheel odometry"


def real_bench(folder: Path) -> Measured:
    """``mplog bench real``: every recording of ``folder`` with the issue's targets met or missed."""
    found = benchmark_real(folder)
    lines: list[object] = []
    for rec in found:
        if "left_out" in rec:
            lines.append(f"{rec['recording']}: left out ({rec['left_out']})")
            continue
        rec["targets"] = verdicts(rec)
        lines.append(f"{rec['recording']} ({rec['scan_topic']}, {rec['odometry_topic']}):")
        lines.extend(f"  {row(r)}" for r in rec["runs"])
        lines.append("  targets: " + ", ".join(f"{k} {'met' if v else 'MISSED'}" for k, v in rec["targets"].items()))
    return Measured("real", 1, lines, {"folder": folder.name, "recordings": found})
