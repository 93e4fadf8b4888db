"""Fixtures for the ingest tests (bag reading, odometry, map, primitives, ``mplog info/extract/eval``).

Normal bags come from ``mplog synth`` once per session (short, coarse azimuth step, so they are quick);
odd ones are made by ``bagtools`` with rosbags directly.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from mplog_cli import invoke

SYNTH_SECONDS = 8.0
SYNTH_AZIMUTH = 1.0  # degrees: 360 columns, 5760 rays a scan


@pytest.fixture(scope="session")
def synth_bags(tmp_path_factory) -> dict[str, Path]:
    """The same short teleop log in the lab, as MCAP, sqlite3 and ROS1."""
    folder = tmp_path_factory.mktemp("synth")
    made = {}
    for fmt, name in (("mcap", "lab.mcap"), ("db3", "lab.db3"), ("bag1", "lab.bag")):
        made[fmt] = folder / name
        args = ("--world", "lab", "--seed", "3", "--duration", str(SYNTH_SECONDS), "--azimuth-step", str(SYNTH_AZIMUTH))
        assert invoke("synth", *args, "--format", fmt, "--output", str(made[fmt])) == 0
    return made


@pytest.fixture(scope="session")
def synth_bag(synth_bags) -> Path:
    return synth_bags["mcap"]


@pytest.fixture(scope="session")
def extracted(synth_bag, tmp_path_factory):
    """``mplog extract`` of the MCAP synth bag: (output folder, ExtractResult)."""
    from mplog.extraction import extract, write_outputs

    out = tmp_path_factory.mktemp("extract")
    result = extract(synth_bag)
    write_outputs(result, out)
    return out, result
