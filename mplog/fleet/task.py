"""One log's work, as one Dask task: extract it, estimate its degradation, store the folder whole.

Runs inside a worker process, so it takes and returns plain values (paths as strings, dicts). KISS-ICP
runs on one thread: the cluster, not the task, does the parallelism. A log that cannot be processed
comes back as a failure with its one-line error, so the other logs go on.
"""

from __future__ import annotations

import os
import shutil
import time
import traceback
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mplog.errors import MplogError
from mplog.fleet.store import DONE, STAGING_PREFIX, FleetSettings

ESTIMATES = "estimates.json"


@dataclass(frozen=True)
class LogOutcome:
    """What a task reports back: done (with its seconds) or failed (with its error)."""

    folder: str
    ok: bool
    error: str = ""
    seconds: float = 0.0
    worker_pid: int = 0


def process_log(bag: str, folder: str, settings: FleetSettings) -> LogOutcome:
    """Extract ``bag`` and estimate its degradation into ``folder`` (renamed into place only when complete)."""
    start = time.process_time()
    target = Path(folder)
    stage = target.parent / f"{STAGING_PREFIX}{target.name}-{uuid.uuid4().hex[:8]}"
    try:
        _run(Path(bag), stage, settings)
        if target.exists():  # an earlier attempt of the same task finished (its worker died after renaming)
            shutil.rmtree(stage, ignore_errors=True)
        else:
            os.rename(stage, target)
    except MplogError as exc:
        return _failed(folder, " ".join(str(exc).split()), stage)
    except Exception as exc:  # a corrupt log may fail anywhere in a third-party reader; report it, go on
        last = traceback.extract_tb(exc.__traceback__)[-1]
        detail = " ".join(str(exc).split()) or type(exc).__name__
        return _failed(folder, f"{type(exc).__name__}: {detail} (at {Path(last.filename).name}:{last.lineno})", stage)
    return LogOutcome(folder, True, seconds=time.process_time() - start, worker_pid=os.getpid())


def _failed(folder: str, error: str, stage: Path) -> LogOutcome:
    shutil.rmtree(stage, ignore_errors=True)
    return LogOutcome(folder, False, error=error, worker_pid=os.getpid())


def _run(bag: Path, stage: Path, settings: FleetSettings) -> None:
    from mplog.extraction import ExtractOptions
    from mplog.io.bag import open_bag
    from mplog.io.jsonfile import write_document
    from mplog.odometry.lidar import OdometryConfig
    from mplog.report.degradation import DegradationConfig, estimate_degradation
    from mplog.report.logs import load_log
    from mplog.robot import Robot

    robot = Robot.load(settings.robot_description)
    options = ExtractOptions(
        cmd_topic=settings.cmd_topic,
        pose_topic=settings.pose_topic,
        localization=settings.localization,
        odometry=OdometryConfig(threads=1),
    )
    notes: list[str] = []
    log = load_log(bag, stage, options, on_note=notes.append, robot=robot, seed=settings.seed)
    body: dict[str, Any] = {"notes": notes, "truth": log.truth}
    try:
        estimates, _ = estimate_degradation(
            log.trajectory,
            log.commands,
            robot,
            DegradationConfig(bootstrap=settings.bootstrap),
            settings.seed,
            log.smoothing,
        )
        body["estimates"] = estimates.to_dict()
    except MplogError as exc:  # too little motion to estimate from: the log is done, without estimates
        body["estimates"] = None
        body["refused"] = " ".join(str(exc).split())
    write_document(stage / ESTIMATES, "fleet_estimates", 1, body)
    with open_bag(bag) as opened:
        bag_start = opened.start_time
    write_document(stage / DONE, "fleet_log", 1, {"bag": str(bag), "bag_start": bag_start, "settings": settings.key()})
