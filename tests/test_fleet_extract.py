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


def _start(*args: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [str(Path(sys.executable).parent / "dask"), *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def test_scheduler_by_address_survives_a_killed_worker(bags: list[Path], tmp_path: Path) -> None:
    scheduler_file = tmp_path / "scheduler.json"
    scheduler = _start(
        "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(scheduler_file)
    )
    workers: list[subprocess.Popen[bytes]] = []
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)
        import json

        address = json.loads(scheduler_file.read_text())["address"]
        worker_args = ("--nthreads", "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1")
        workers = [_start("worker", address, *worker_args) for _ in range(2)]
        killed: list[int] = []

        def kill_the_busy_other(client, outcome) -> None:
            if killed:
                return
            pids = client.run(os.getpid)
            busy = {pids[addr] for addr, keys in client.processing().items() if keys and addr in pids}
            victims = [w.pid for w in workers if w.pid != outcome.worker_pid and w.pid in busy]
            if victims:
                os.kill(victims[0], signal.SIGKILL)
                killed.append(victims[0])

        from distributed import Client

        with Client(address, timeout="60s") as client:
            client.wait_for_workers(2, timeout=60)
        fleet = _fleet_of(bags, tmp_path / "in")
        run = fleet_extract(
            collect_logs([fleet]), tmp_path / "out", SETTINGS, scheduler=address, on_result=kill_the_busy_other
        )
        assert killed, "a worker was busy with a log when the first one finished, and was killed"
        assert len(run.done) == 4 and not run.failed
        assert workers[[w.pid for w in workers].index(killed[0])].wait(timeout=10) == -signal.SIGKILL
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


def test_unreachable_scheduler_is_one_quick_line(tmp_path: Path, bags: list[Path], mplog) -> None:
    start = time.monotonic()
    code, _, err = mplog(
        "fleet", "extract", bags[0], "--robot-name", "r", "-o", tmp_path, "--scheduler", "tcp://127.0.0.1:9"
    )
    assert code == 2 and "cannot reach a Dask scheduler" in err and err.count("\n") == 1
    assert time.monotonic() - start < 15
