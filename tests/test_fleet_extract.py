"""mplog fleet extract on Dask: a LocalCluster of 2 processes, a scheduler and workers started here and
used by address, a worker killed mid-run, a corrupt log among good ones, a re-run that skips all done."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hang import HANG

from mplog.fleet.extract import fleet_extract
from mplog.fleet.inputs import collect_logs
from mplog.fleet.store import LOGS, STAGING_PREFIX, FleetSettings, read_index

SETTINGS = FleetSettings(bootstrap=20)


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Four short, coarse logs of two robots (ROBOT/ folders)."""
    from mplog.robot import Robot
    from mplog.sim.lidar import Vlp16
    from mplog.sim.synth import SynthSettings, synthesize
    from mplog.world import World

    root = tmp_path_factory.mktemp("fleet")
    base = SynthSettings(World.load("lab"), Robot.load("jackal"), duration=8.0, lidar=Vlp16(azimuth_step_deg=6.0))
    out = []
    for i in range(4):
        path = root / f"r{i % 2}" / f"log{i}.mcap"
        synthesize(SynthSettings(**{**base.__dict__, "seed": i}), path, "mcap")
        out.append(path)
    return out


def _fleet_of(bags: list[Path], folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for bag in bags:
        (folder / bag.parent.name).mkdir(exist_ok=True)
        shutil.copy(bag, folder / bag.parent.name / bag.name)
    return folder


def _no_staging(fleet_dir: Path) -> bool:
    return not list((fleet_dir / LOGS).glob(STAGING_PREFIX + "*"))


@pytest.mark.slow
def test_local_cluster_corrupt_log_and_rerun(bags: list[Path], tmp_path: Path) -> None:
    fleet = _fleet_of(bags[:2], tmp_path / "in")
    corrupt = fleet / "r1" / "broken.mcap"
    corrupt.write_bytes(bags[0].read_bytes()[:50_000])
    out = tmp_path / "out"
    run = fleet_extract(collect_logs([fleet]), out, SETTINGS, workers=2)
    assert len(run.done) == 2 and list(run.failed) == [str(corrupt)] and not run.skipped
    assert "cannot read the bag" in run.failed[str(corrupt)]
    index = read_index(out)
    assert sorted(e["robot"] for e in index.values()) == ["r0", "r1"]
    assert all((out / LOGS / name / "estimates.json").is_file() for name in index)
    assert _no_staging(out)
    again = fleet_extract(collect_logs([fleet]), out, SETTINGS, workers=2)
    assert not again.done and len(again.skipped) == 2 and list(again.failed) == [str(corrupt)]
    changed = fleet_extract(collect_logs([fleet]), out, FleetSettings(bootstrap=30), workers=1)
    assert len(changed.done) == 2, "other settings make other results"


GATE = """
# Preloaded by the test's workers (dask worker --preload): the worker started with FLEET_GATE=hold does its
# first log's work, tells the scheduler (Event 'held'), and then waits until it is killed, before renaming
# the log's folder into place; the other worker finishes no log before that. So when the first result
# arrives, the held worker is inside a task with its staging folder written, on any machine at any load.
import os

from distributed import Event

import mplog.fleet.task as task

_real = getattr(task, "_ungated_run", task._run)  # Dask may import a preload file more than once
task._ungated_run = _real


def _gated(bag, stage, settings):
    _real(bag, stage, settings)
    if os.environ["FLEET_GATE"] == "hold":
        Event("held").set()
        Event("never").wait()
    elif not Event("held").wait(timeout=HANG):
        raise RuntimeError("the held worker never took a log")


task._run = _gated
"""


def _start(*args: str, env: dict[str, str] | None = None) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [str(Path(sys.executable).parent / "dask"), *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
    )


def _scheduler_address(scheduler_file: Path, scheduler: subprocess.Popen[bytes]) -> str:
    """The address the scheduler writes once it listens (read whole: it may be mid-write)."""
    import json

    deadline = time.monotonic() + HANG
    while time.monotonic() < deadline and scheduler.poll() is None:
        try:
            return str(json.loads(scheduler_file.read_text())["address"])
        except (OSError, ValueError, KeyError):
            time.sleep(0.1)
    pytest.fail(f"the scheduler exited ({scheduler.poll()}) or hung before writing {scheduler_file}")


@pytest.mark.slow
def test_scheduler_by_address_survives_a_killed_worker(bags: list[Path], tmp_path: Path) -> None:
    """Two workers on a scheduler by address; when the first log is done, the other worker, mid-task (held
    there by the preloaded gate), is killed: Dask reruns its logs on the survivor, every log is done once,
    and the next run removes the killed task's staging folder."""
    scheduler_file = tmp_path / "scheduler.json"
    scheduler = _start(
        "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(scheduler_file)
    )
    workers: list[subprocess.Popen[bytes]] = []
    try:
        address = _scheduler_address(scheduler_file, scheduler)
        gate = tmp_path / "gate.py"
        gate.write_text(f"HANG = {HANG}\n{GATE}")
        worker_args = ("--nthreads", "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1", "--preload", str(gate))
        workers = [
            _start("worker", address, *worker_args, env={**os.environ, "FLEET_GATE": role}) for role in ("go", "hold")
        ]
        held = workers[1]
        killed: list[int] = []

        def kill_the_held_worker(client, outcome) -> None:
            assert outcome.worker_pid == workers[0].pid, "only the worker that goes on finishes a log"
            if not killed:
                os.kill(held.pid, signal.SIGKILL)
                killed.append(held.pid)

        from distributed import Client

        with Client(address, timeout=f"{HANG}s") as client:
            client.wait_for_workers(2, timeout=HANG)
        fleet = _fleet_of(bags, tmp_path / "in")
        run = fleet_extract(
            collect_logs([fleet]), tmp_path / "out", SETTINGS, scheduler=address, on_result=kill_the_held_worker
        )
        assert killed == [held.pid]
        assert len(run.done) == 4 and not run.failed and run.worker_pids == {workers[0].pid}
        assert held.wait(timeout=HANG) == -signal.SIGKILL
        assert not _no_staging(tmp_path / "out"), "the killed task left its staging folder"
        again = fleet_extract(collect_logs([fleet]), tmp_path / "out", SETTINGS, scheduler=address)
        assert len(again.skipped) == 4 and not again.done
        assert _no_staging(tmp_path / "out"), "the killed task's staging folder is gone"
    finally:
        for process in [*workers, scheduler]:
            if process.poll() is None:
                process.send_signal(signal.SIGTERM)
        for process in [*workers, scheduler]:
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def test_unreachable_scheduler_is_one_quick_line(tmp_path: Path, bags: list[Path], mplog) -> None:
    """One line within the engine's connect timeout (3 s), not Dask's default 30 s (importing Dask is not timed)."""
    import distributed  # noqa: F401

    start = time.monotonic()
    code, _, err = mplog(
        "fleet", "extract", bags[0], "--robot-name", "r", "-o", tmp_path, "--scheduler", "tcp://127.0.0.1:9"
    )
    assert code == 2 and "cannot reach a Dask scheduler" in err and err.count("\n") == 1
    assert time.monotonic() - start < 15
