"""``mplog fleet report``: every robot's estimates over its logs, alerts, onsets, ``fleet.md``, ``fleet.json``.

Reads the fleet folder ``mplog fleet extract`` made: per log its degradation estimates (``estimates.json``)
and, from ``index.json``, its robot and date (the manifest's, else the bag's start). Per robot and
quantity the series, alert and onset come from ``mplog.fleet.series``; the figures are a timeline per
robot and a fleet overview (one row per robot, coloured by its worst finding).
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from mplog.errors import InputError
from mplog.fleet.series import QuantitySeries, track
from mplog.fleet.store import DONE, LOGS, fleet_folder, read_index
from mplog.fleet.task import ESTIMATES
from mplog.io.atomic import write_text
from mplog.io.jsonfile import read_document, write_document
from mplog.report.verdict import Thresholds
from mplog.robot import Robot

FLEET_FORMAT_VERSION = 1
QUANTITIES = ("left_top_speed", "right_top_speed", "radius_ratio", "track_scale", "speed_gain")


@dataclass(frozen=True)
class LogPoint:
    folder: str
    robot: str
    recorded_at: datetime
    estimates: dict[str, Any] | None


@dataclass(frozen=True)
class RobotHistory:
    robot: str
    logs: list[LogPoint]
    series: list[QuantitySeries]

    @property
    def alerts(self) -> list[QuantitySeries]:
        return [s for s in self.series if s.alert_index is not None]


@dataclass(frozen=True)
class FleetThresholds:
    """When a change against the robot's reference is an alert. The single-log report's (``Thresholds``),
    except the radius ratio: between short healthy logs of one robot it moves by more than the single log's 2%,
    which would flag a healthy robot (``mplog bench report --duration 15 --healthy N`` prints that spread)."""

    top_speed: float = Thresholds().cap_change
    radius_ratio: float = 0.03
    track_scale: float = Thresholds().track_scale
    speed_gain: float = Thresholds().speed_gain


def _value(estimates: dict[str, Any], quantity: str) -> tuple[float, float]:
    """The estimate and its standard deviation; a side's top speed only where it saturates (NaN elsewhere:
    a side that follows every command shows no cap, and its largest command says nothing)."""
    if quantity.endswith("_top_speed"):
        cap = estimates[quantity.split("_")[0]]["cap"]
        return (float(cap["value"]), float(cap["std"])) if cap else (np.nan, np.nan)
    e = estimates[quantity]
    return float(e["value"]), float(e["std"] if e["std"] is not None else np.nan)


def _threshold(quantity: str, th: FleetThresholds) -> float:
    return th.top_speed if quantity.endswith("_top_speed") else float(getattr(th, quantity))


def load_points(fleet_dir: Path) -> list[LogPoint]:
    points = []
    for name, entry in read_index(fleet_folder(fleet_dir)).items():
        folder = fleet_dir / LOGS / name
        done = read_document(folder / DONE, "fleet_log", 1)
        when = entry.get("recorded_at")
        recorded = datetime.fromisoformat(when) if when else datetime.fromtimestamp(done["bag_start"], timezone.utc)
        estimates = read_document(folder / ESTIMATES, "fleet_estimates", 1).get("estimates")
        points.append(LogPoint(name, entry["robot"], recorded, estimates))
    if not points:
        raise InputError(f"{fleet_dir}: the fleet folder holds no processed logs")
    return points


def histories(
    points: list[LogPoint], robot: Robot, reference_logs: int = 2, thresholds: FleetThresholds | None = None
) -> list[RobotHistory]:
    """Each robot's series; a robot needs ``reference_logs`` logs with estimates and one more. A top speed is
    stated against the reference logs' caps, or the motors' top speed where they did not saturate."""
    th = thresholds or FleetThresholds()
    first = min(p.recorded_at for p in points)
    out = []
    for name in sorted({p.robot for p in points}):
        logs = sorted((p for p in points if p.robot == name and p.estimates is not None), key=lambda p: p.recorded_at)
        days = np.array([(p.recorded_at - first).total_seconds() / 86400.0 for p in logs])
        series = []
        if len(logs) > reference_logs:
            for q in QUANTITIES:
                values = np.array([_value(p.estimates, q) for p in logs])  # type: ignore[arg-type]
                if q.endswith("_top_speed"):
                    reference = values[:reference_logs, 0]
                    nominal = np.where(np.isnan(reference), robot.max_wheel_speed, reference)
                    values[:reference_logs, 0] = nominal
                    values[reference_logs:, 0] = np.where(
                        np.isnan(values[reference_logs:, 0]), np.mean(nominal), values[reference_logs:, 0]
                    )
                    values[:, 1] = np.nan_to_num(values[:, 1])
                series.append(track(q, days, values[:, 0], values[:, 1], _threshold(q, th), reference_logs))
        out.append(RobotHistory(name, logs, series))
    return out


def _status(h: RobotHistory, reference_logs: int) -> str:
    if len(h.logs) <= reference_logs:
        return f"too few logs with estimates ({len(h.logs)}; needs more than {reference_logs})"
    return "healthy" if not h.alerts else "degrading: " + ", ".join(s.quantity for s in h.alerts)


def fleet_json(hs: list[RobotHistory], reference_logs: int) -> dict[str, Any]:
    robots = []
    for h in hs:
        robots.append(
            {
                "robot": h.robot,
                "status": _status(h, reference_logs),
                "logs": [{"folder": p.folder, "recorded_at": p.recorded_at.isoformat()} for p in h.logs],
                "quantities": [
                    {
                        "quantity": s.quantity,
                        "threshold": s.threshold,
                        "change": s.change.tolist(),
                        "change_std": s.change_std.tolist(),
                        "alert": None
                        if s.alert_index is None
                        else {
                            "first_log": h.logs[s.alert_index].folder,
                            "recorded_at": h.logs[s.alert_index].recorded_at.isoformat(),
                            "change": float(s.change[s.alert_index]),
                        },
                        "onset": None
                        if s.onset is None
                        else {"model": s.onset.model, "day": s.onset.day, "size": s.onset.size},
                    }
                    for s in h.series
                ],
            }
        )
    return {"reference_logs": reference_logs, "robots": robots}


def fleet_markdown(hs: list[RobotHistory], reference_logs: int, figures: list[str]) -> str:
    lines = ["# Fleet report", "", f"Each robot against its own first {reference_logs} logs.", ""]
    lines += ["| robot | logs | status |", "|---|---|---|"]
    lines += [f"| {h.robot} | {len(h.logs)} | {_status(h, reference_logs)} |" for h in hs]
    lines += ["", "## Alerts", ""]
    any_alert = False
    for h in hs:
        for s in h.alerts:
            any_alert = True
            i = s.alert_index
            assert i is not None and s.onset is not None
            rate = (
                f"{100 * s.onset.size:+.1f}% a day" if s.onset.model == "ramp" else f"{100 * s.onset.size:+.0f}% step"
            )
            lines.append(
                f"- **{h.robot}** {s.quantity}: {100 * s.change[i]:+.1f}% (threshold {100 * s.threshold:.0f}%) "
                f"first in "
                f"log {h.logs[i].folder} of {h.logs[i].recorded_at:%Y-%m-%d %H:%M}; onset day {s.onset.day:.1f} "
                f"({s.onset.model}, {rate})"
            )
    if not any_alert:
        lines.append("None: no quantity of any robot passed its threshold.")
    lines += ["", "## Figures", ""] + [f"![{name}]({name})" for name in figures]
    return "\n".join(lines) + "\n"


def make_fleet_report(
    fleet_dir: Path, output: Path, robot: Robot | None = None, reference_logs: int = 2
) -> list[RobotHistory]:
    """Write ``fleet.md``, ``fleet.json`` and the figures into ``output``."""
    from mplog.fleet import figures

    if reference_logs < 1:
        raise InputError(f"--reference-logs must be at least 1, got {reference_logs}")
    hs = histories(load_points(fleet_dir), robot or Robot.load("jackal"), reference_logs)
    output.mkdir(parents=True, exist_ok=True)
    names = [figures.overview_figure(hs, output / "overview.png").name]
    names += [figures.timeline_figure(h, output / f"timeline_{h.robot}.png").name for h in hs if h.series]
    write_document(output / "fleet.json", "fleet", FLEET_FORMAT_VERSION, fleet_json(hs, reference_logs))
    write_text(output / "fleet.md", fleet_markdown(hs, reference_logs, names))
    return hs


def summary_lines(hs: list[RobotHistory], reference_logs: int) -> list[str]:
    return [f"{h.robot} {_status(h, reference_logs)}" for h in hs]
