"""``mplog fleet extract``: every new or changed log of the fleet, one Dask task each, into a fleet folder."""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mplog.errors import InputError
from mplog.fleet.engine import dask_client, map_tasks
from mplog.fleet.inputs import FleetLog
from mplog.fleet.store import (
    FleetSettings,
    content_hash,
    is_done,
    log_folder,
    read_index,
    remove_stale_staging,
    write_index,
)
from mplog.fleet.task import LogOutcome, process_log
from mplog.io.jsonfile import write_document
from mplog.progress import task

SUMMARY = "extract.json"


@dataclass
class ExtractRun:
    """What one ``mplog fleet extract`` did, log by log."""

    fleet_dir: Path
    done: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    """Source path -> its one-line error."""
    wall_seconds: float = 0.0
    task_cpu_seconds: float = 0.0
    worker_pids: set[int] = field(default_factory=set)

    def describe(self) -> str:
        text = (
            f"{self.fleet_dir}: {len(self.done)} logs processed, {len(self.skipped)} already done, "
            f"{len(self.failed)} failed, in {self.wall_seconds:.1f} s"
        )
        return text + "".join(f"\n  failed: {path}: {error}" for path, error in sorted(self.failed.items()))


def fleet_extract(
    logs: list[FleetLog],
    fleet_dir: Path,
    settings: FleetSettings | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[..., Any] = task,
    on_result: Callable[[Any, LogOutcome], None] | None = None,
) -> ExtractRun:
    """Process every log not already in ``fleet_dir`` (same content, same settings) on the Dask cluster.

    ``progress(description, total)`` is the progress bar over the logs to run (``mplog.progress.task``);
    ``on_result(client, outcome)`` sees each outcome as it arrives (the tests kill a worker there).
    """
    settings = settings or FleetSettings()
    start = time.perf_counter()
    run = ExtractRun(fleet_dir)
    fleet_dir.mkdir(parents=True, exist_ok=True)
    remove_stale_staging(fleet_dir)
    index = read_index(fleet_dir)
    todo = _claim(logs, fleet_dir, settings, index, run)
    if todo:
        names = list(todo)
        with dask_client(workers, scheduler) as client, progress("fleet extract (logs)", len(names)) as advance:
            tag = uuid.uuid4().hex[:8]

            def record(key: str, outcome: Any) -> None:
                name = key.split("/", 1)[1]
                source = str(todo[name].path)
                if not isinstance(outcome, LogOutcome):  # Dask gave up on the task (KilledWorker)
                    run.failed[source] = f"{type(outcome).__name__}: {' '.join(str(outcome).split())}"
                elif outcome.ok:
                    run.done.append(source)
                    run.task_cpu_seconds += outcome.seconds
                    run.worker_pids.add(outcome.worker_pid)
                else:
                    run.failed[source] = outcome.error
                if on_result is not None and isinstance(outcome, LogOutcome):
                    on_result(client, outcome)
                advance(1)

            map_tasks(
                client,
                process_log,
                [(str(todo[n].path.resolve()), str((fleet_dir / "logs" / n).resolve()), settings) for n in names],
                [f"fleet-{tag}/{n}" for n in names],
                record,
            )
    write_index(fleet_dir, {name: entry for name, entry in index.items() if is_done(fleet_dir / "logs" / name)})
    run.wall_seconds = time.perf_counter() - start
    _write_summary(run)
    return run


def _claim(
    logs: list[FleetLog], fleet_dir: Path, settings: FleetSettings, index: dict[str, Any], run: ExtractRun
) -> dict[str, FleetLog]:
    """Enter every log in ``index`` under its robot and return those still to process, by folder name; the ones
    already done go to ``run.skipped``. One log claimed by two robots, now or before, is a one-line error."""
    todo: dict[str, FleetLog] = {}
    for log in logs:
        folder = log_folder(fleet_dir, content_hash(log.path), settings)
        claimed = todo.get(folder.name)
        if claimed is not None and claimed.robot != log.robot:
            raise InputError(
                f"{log.path} and {claimed.path} are the same log, claimed by {claimed.robot} and {log.robot}"
            )
        entry = index.get(folder.name)
        if entry is not None and entry["robot"] != log.robot:
            raise InputError(
                f"{log.path}: already in {fleet_dir} as a log of {entry['robot']}, now claimed by {log.robot}"
            )
        index[folder.name] = {
            "robot": log.robot,
            "source": str(log.path),
            "recorded_at": log.recorded_at.isoformat() if log.recorded_at is not None else None,
        }
        if is_done(folder):
            run.skipped.append(str(log.path))
        else:
            todo[folder.name] = log
    return todo


def _write_summary(run: ExtractRun) -> None:
    """The run's ``SUMMARY`` document in its fleet folder."""
    write_document(
        run.fleet_dir / SUMMARY,
        "fleet_extract",
        1,
        {
            "processed": sorted(run.done),
            "skipped": sorted(run.skipped),
            "failed": dict(sorted(run.failed.items())),
            "wall_seconds": run.wall_seconds,
            "task_cpu_seconds": run.task_cpu_seconds,
        },
    )
