"""Damaged bags of every storage, fed to ``mplog info`` and ``mplog extract`` (``mplog bench fuzz``: ``fuzz_bench``).

Each case is a copy of a small bag with one seeded mutation: a truncation at a random offset, flipped
bytes, a zeroed range, two chunks swapped (ROS 1 and MCAP chunk records, sqlite3 pages), or index
records removed (ROS 1 index data and chunk info, MCAP message and chunk indexes; for sqlite3, its
metadata.yaml damaged). Every case must end in success or a one-line ``mplog: error:`` with exit code
2: never a traceback, never a hang past the time limit, never a changed input file. The copy is hashed
before and after the run to prove the input untouched.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import struct
import subprocess
import sys
import tempfile
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mplog.bench.record import Measured
from mplog.errors import InputError
from mplog.io.storage_ros1_scan import MAGIC as ROS1_MAGIC
from mplog.io.storage_ros1_scan import OP_CHUNK, OP_CHUNK_INFO, OP_INDEX, read_records

MUTATIONS = ("truncate", "flip", "zero", "swap_chunks", "drop_index")
OUTCOMES = ("ok", "error", "traceback", "hang", "changed_input", "bad_error")
"""``bad_error``: exit code 2 but not one ``mplog: error:`` line, or another non-zero exit without a traceback."""
MCAP_MAGIC = b"\x89MCAP0\r\n"
MCAP_CHUNK, MCAP_MESSAGE_INDEX, MCAP_CHUNK_INDEX = 0x06, 0x07, 0x08
SQLITE_PAGE = 4096


@dataclass(frozen=True)
class Source:
    name: str
    storage: str
    """``ros1``, ``mcap`` or ``sqlite3``."""
    path: Path
    """A file, or a rosbag2 folder (its storage file is what is mutated)."""


@dataclass(frozen=True)
class Case:
    source: Source
    mutation: str
    path: Path
    """The damaged copy (a file, or a folder for a rosbag2 folder source)."""
    detail: str


@dataclass(frozen=True)
class Outcome:
    case: Case
    command: str
    status: str
    """One of ``OUTCOMES``."""
    message: str
    seconds: float


def _ros1_spans(data: bytes) -> list[tuple[int, int, int]]:
    """(op, start, end) of the top-level records of a ROS 1 bag, as far as they parse."""
    spans = []
    try:
        for pos, fields, start, length in read_records(memoryview(data)[len(ROS1_MAGIC) :], len(ROS1_MAGIC)):
            spans.append((fields["op"][0], pos + len(ROS1_MAGIC), start + len(ROS1_MAGIC) + length))
    except Exception:  # the spans up to the damage are what the mutation needs
        pass
    return spans


def _mcap_spans(data: bytes) -> list[tuple[int, int, int]]:
    """(opcode, start, end) of the top-level records of an MCAP file."""
    spans, pos = [], len(MCAP_MAGIC)
    while pos + 9 <= len(data):
        op = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        end = pos + 9 + length
        if end > len(data):
            break
        spans.append((op, pos, end))
        pos = end
    return spans


def _swap(data: bytes, a: tuple[int, int, int], b: tuple[int, int, int]) -> bytes:
    (_, s1, e1), (_, s2, e2) = sorted([a, b], key=lambda s: s[1])
    return data[:s1] + data[s2:e2] + data[e1:s2] + data[s1:e1] + data[e2:]


def _without(data: bytes, spans: list[tuple[int, int, int]]) -> bytes:
    keep, pos = [], 0
    for _, start, end in sorted(spans, key=lambda s: s[1]):
        keep.append(data[pos:start])
        pos = end
    keep.append(data[pos:])
    return b"".join(keep)


def mutate(data: bytes, storage: str, mutation: str, rng: np.random.Generator) -> tuple[bytes, str]:
    """The damaged bytes and a few words on what was done."""
    n = len(data)
    if mutation == "truncate":
        cut = int(rng.integers(0, n))
        return data[:cut], f"cut at byte {cut} of {n}"
    if mutation == "flip":
        out = bytearray(data)
        where = rng.integers(0, n, size=int(rng.integers(1, 9)))
        for i in where:
            out[i] ^= 1 << int(rng.integers(0, 8))
        return bytes(out), f"{len(where)} bits flipped near byte {int(where.min())}"
    if mutation == "zero":
        start = int(rng.integers(0, n))
        size = int(rng.integers(1, 4097))
        return data[:start] + bytes(min(size, n - start)) + data[start + size :], f"{size} bytes zeroed at {start}"
    if storage == "sqlite3":
        pages = n // SQLITE_PAGE
        if mutation == "swap_chunks" and pages >= 3:
            a, b = sorted(rng.choice(np.arange(1, pages), size=2, replace=False))
            spans = [(0, a * SQLITE_PAGE, (a + 1) * SQLITE_PAGE), (0, b * SQLITE_PAGE, (b + 1) * SQLITE_PAGE)]
            return _swap(data, *spans), f"pages {a} and {b} swapped"
        return mutate(data, storage, "zero", rng)
    spans = _ros1_spans(data) if storage == "ros1" else _mcap_spans(data)
    chunk_op = OP_CHUNK if storage == "ros1" else MCAP_CHUNK
    index_ops = (OP_INDEX, OP_CHUNK_INFO) if storage == "ros1" else (MCAP_MESSAGE_INDEX, MCAP_CHUNK_INDEX)
    if mutation == "swap_chunks":
        chunks = [s for s in spans if s[0] == chunk_op]
        if len(chunks) < 2:
            return mutate(data, storage, "flip", rng)
        i, j = rng.choice(len(chunks), size=2, replace=False)
        return _swap(data, chunks[i], chunks[j]), f"chunks {min(i, j)} and {max(i, j)} swapped"
    indexes = [s for s in spans if s[0] in index_ops]
    if not indexes:
        return mutate(data, storage, "truncate", rng)
    count = int(rng.integers(1, len(indexes) + 1))
    chosen = [indexes[k] for k in rng.choice(len(indexes), size=count, replace=False)]
    return _without(data, chosen), f"{count} of {len(indexes)} index records removed"


def _storage_file(path: Path) -> Path:
    if path.is_file():
        return path
    return next(p for p in sorted(path.iterdir()) if p.suffix in (".db3", ".mcap"))


def make_cases(sources: list[Source], per_source: int, seed: int, folder: Path) -> list[Case]:
    """``per_source`` damaged copies of each source under ``folder``, mutations taken in turn."""
    rng = np.random.default_rng(seed)
    cases = []
    for source in sources:
        data = _storage_file(source.path).read_bytes()
        for k in range(per_source):
            mutation = MUTATIONS[k % len(MUTATIONS)]
            target = folder / f"{source.name}-{k:03d}-{mutation}"
            if source.path.is_dir():
                shutil.copytree(source.path, target)
                for p in target.iterdir():
                    p.chmod(0o644)
                storage_file = _storage_file(target)
                if source.storage == "sqlite3" and mutation == "drop_index" and (target / "metadata.yaml").is_file():
                    text, detail = mutate((target / "metadata.yaml").read_bytes(), "yaml", "flip", rng)
                    (target / "metadata.yaml").write_bytes(text)
                    cases.append(Case(source, mutation, target, f"metadata.yaml: {detail}"))
                    continue
            else:
                storage_file = target.with_suffix(source.path.suffix)
                target = storage_file
            damaged, detail = mutate(data, source.storage, mutation, rng)
            storage_file.write_bytes(damaged)
            cases.append(Case(source, mutation, target, detail))
    return cases


def fingerprint(path: Path) -> str:
    digest = hashlib.sha256()
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    for p in files:
        digest.update(p.name.encode())
        digest.update(p.read_bytes())
    return digest.hexdigest()


def classify(code: int | None, stderr: str) -> tuple[str, str]:
    """The outcome of a finished run (exit ``code``, its ``stderr``) and the line that shows it."""
    lines = [line for line in stderr.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("mplog: error:")]
    if "Traceback (most recent call last)" in stderr:
        return "traceback", lines[-1] if lines else ""
    if code == 0:
        return "ok", ""
    if code == 2 and len(errors) == 1:
        return "error", errors[0]
    return "bad_error", f"exit {code}: " + (lines[-1] if lines else "")


def run_case(
    case: Case, command: str, timeout: float, output: Path, runner: Callable[..., tuple[int | None, str]] | None = None
) -> Outcome:
    """Run ``mplog info`` or ``mplog extract`` on the case (a fresh process by default; ``runner`` runs it
    otherwise, returning exit code (None on a time-out) and stderr)."""
    import time

    args = ["info", str(case.path)] if command == "info" else ["extract", str(case.path), "-o", str(output)]
    if command == "extract":
        args += ["--threads", "1", "--no-library"]
    before = fingerprint(case.path)
    start = time.perf_counter()
    if runner is None:
        env = {**os.environ, "MPLOG_NO_PROGRESS": "1"}
        try:
            done = subprocess.run(
                [sys.executable, "-m", "mplog", *args], capture_output=True, text=True, timeout=timeout, env=env
            )
            code, stderr = done.returncode, done.stderr
        except subprocess.TimeoutExpired:
            code, stderr = None, ""
    else:
        code, stderr = runner(args, timeout)
    seconds = time.perf_counter() - start
    if code is None:
        status, message = "hang", f"no end within {timeout:g} s"
    else:
        status, message = classify(code, stderr)
    if fingerprint(case.path) != before:
        status, message = "changed_input", "the damaged input file was changed"
    return Outcome(case, command, status, message, seconds)


def tally(outcomes: list[Outcome]) -> dict[str, dict[str, int]]:
    """Counts per storage and command, by outcome."""
    table: dict[str, Counter[str]] = {}
    for o in outcomes:
        table.setdefault(f"{o.case.source.storage} {o.command}", Counter())[o.status] += 1
    return {key: {status: counts[status] for status in OUTCOMES if counts[status]} for key, counts in table.items()}


def synthesized_sources(folder: Path, seed: int = 0) -> list[Source]:
    """A 3-second lab log in each storage mplog writes, and each variant of ``bag_variants``."""
    from mplog.bench.bag_variants import VARIANTS
    from mplog.robot import Robot
    from mplog.sim.lidar import Vlp16
    from mplog.sim.synth import SynthSettings, synthesize
    from mplog.world import World

    settings = SynthSettings(
        world=World.load("lab"), robot=Robot.load("jackal"), duration=3.0, seed=seed, lidar=Vlp16(azimuth_step_deg=4.0)
    )
    made = {}
    for storage, name in (("mcap", "synth.mcap"), ("sqlite3", "synth.db3"), ("ros1", "synth.bag")):
        made[storage] = synthesize(settings, folder / name).output
    sources = [Source(f"synth-{storage}", storage, path) for storage, path in made.items()]
    for name, (kind, make, file_name) in VARIANTS.items():
        path = make(made[kind], folder / f"variant-{file_name}")
        storage = "mcap" if path.suffix == ".mcap" else kind
        sources.append(Source(name.replace(" ", "-"), storage, path))
    return sources


def real_sources(realdata: Path) -> list[Source]:
    """The real recordings that are there (nothing is copied: cases are made from their bytes)."""
    found = [
        Source("real-luminar", "ros1", realdata / "embag_luminar" / "test.bag"),
        Source("real-husky", "ros1", realdata / "husky_odom" / "test1.bag"),
        Source("real-nebula", "sqlite3", realdata / "nebula_vlp16"),
    ]
    return [s for s in found if s.path.exists()]


def fuzz_bench(
    cases: int, timeout: float, realdata: Path | None, extract: bool, seed: int, echo: Callable[[str], None]
) -> Measured:
    """``mplog bench fuzz``: ``cases`` damaged copies of every source through ``info`` (and ``extract``), each in a
    fresh process; ``echo`` gets a line for every case that ends otherwise than in success or one error line."""
    if cases < 1 or timeout <= 0:
        raise InputError("--cases must be at least 1 and --timeout positive")
    with tempfile.TemporaryDirectory(prefix="mplog-fuzz-") as tmp:
        folder = Path(tmp)
        sources = synthesized_sources(folder / "sources", seed)
        if realdata is not None:
            sources += real_sources(realdata)
        (folder / "cases").mkdir()
        made = make_cases(sources, cases, seed, folder / "cases")
        outcomes = []
        for i, case in enumerate(made):
            for command in ("info", "extract") if extract else ("info",):
                outcome = run_case(case, command, timeout, folder / "out" / str(i))
                outcomes.append(outcome)
                if outcome.status not in ("ok", "error"):
                    echo(
                        f"{outcome.status}: {command} {case.source.name} {case.mutation} ({case.detail}): "
                        f"{outcome.message}"
                    )
    counts = tally(outcomes)
    lines = [
        f"{key}: " + ", ".join(f"{status} {n}" for status, n in row.items()) for key, row in sorted(counts.items())
    ]
    bad = sum(n for row in counts.values() for status, n in row.items() if status not in ("ok", "error"))
    lines.append(
        f"{len(outcomes)} runs over {len(made)} cases: {bad} ended otherwise than in success or one error line"
    )
    doc = {
        "cases_per_source": cases,
        "extract": extract,
        "counts": counts,
        "outcomes": list(OUTCOMES),
        "cases": [
            {
                "source": o.case.source.name,
                "storage": o.case.source.storage,
                "mutation": o.case.mutation,
                "detail": o.case.detail,
                "command": o.command,
                "status": o.status,
                "message": o.message,
                "seconds": round(o.seconds, 3),
            }
            for o in outcomes
        ],
    }
    return Measured("fuzz", 1, lines, doc)


def headline(doc: dict[str, Any]) -> str:
    """The measured cell of ``mplog bench fuzz``: runs by outcome."""
    totals: Counter[str] = Counter()
    for row in doc["counts"].values():
        totals.update(row)
    parts = ", ".join(f"{totals[o]} {o}" for o in OUTCOMES if totals[o])
    return f"{sum(totals.values())} runs: {parts}"
