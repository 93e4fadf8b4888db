import json

import numpy as np
import pytest

from mplog.errors import ConfigError, InputError, MplogError
from mplog.primitives.kinematic import designed_library, integrate_twists
from mplog.primitives.library import Library
from mplog.robot import Robot


@pytest.fixture
def designed() -> Library:
    return designed_library(Robot.load("jackal"), speeds=(0.0, 0.5), turn_rates=(-1.0, 0.0, 1.0))


def test_integration_is_exact_for_arcs_and_lines():
    dt = np.full(5, 0.2)
    line = integrate_twists(np.tile([0.5, 0.0], (5, 1)), dt)
    assert np.allclose(line[-1], [0.5, 0.0, 0.0])
    spin = integrate_twists(np.tile([0.0, 1.0], (5, 1)), dt)
    assert np.allclose(spin[:, :2], 0.0) and spin[-1, 2] == pytest.approx(1.0)
    # Half a circle of radius 1 m: v = pi/2 m/s and w = pi/2 rad/s held for 2 s end at (0, 2, pi).
    half = integrate_twists(np.tile([np.pi / 2, np.pi / 2], (4, 1)), np.full(4, 0.5))
    assert np.allclose(half[-1, :2], [0.0, 2.0]) and abs(abs(half[-1, 2]) - np.pi) < 1e-9
    batch = integrate_twists(np.stack([np.tile([0.5, 0.0], (5, 1)), np.tile([0.0, 1.0], (5, 1))]), dt)
    assert np.allclose(batch[0], line) and np.allclose(batch[1], spin)


def test_designed_library_grid_and_limits(designed):
    assert len(designed) == 5, "the (0, 0) command is left out of the 2 x 3 grid"
    assert designed.kind == "designed"
    commands = {tuple(mp.commands[0]) for _, mp in designed.enabled_exemplars()}
    assert (0.0, 0.0) not in commands and (0.5, 1.0) in commands
    assert all(mp.samples == 5 and mp.duration == pytest.approx(1.0) for _, mp in designed.enabled_exemplars())
    with pytest.raises(ConfigError, match="limits"):
        designed_library(Robot.load("jackal"), speeds=(3.0,), turn_rates=(0.0,))
    with pytest.raises(ConfigError, match="wheel"):
        designed_library(Robot.load("jackal"), speeds=(1.9,), turn_rates=(3.0,))


def test_plain_operations_for_the_adaptive_planner(designed):
    ids = [cid for cid, _ in designed.enabled_exemplars()]
    assert ids == sorted(ids) == list(range(5))
    assert designed.vote(2) == 1 and designed.vote(2, -3) == -2
    _, observed = designed.enabled_exemplars()[0]
    cid = designed.add_candidate(observed)
    assert cid == 5 and designed.cluster(cid).candidate and not designed.cluster(cid).enabled
    assert cid not in [i for i, _ in designed.enabled_exemplars()]
    assert [c.id for c in designed.candidates()] == [cid]
    designed.promote(cid)
    assert cid in [i for i, _ in designed.enabled_exemplars()] and not designed.candidates()
    designed.set_enabled(1, False)
    assert 1 not in [i for i, _ in designed.enabled_exemplars()]
    with pytest.raises(MplogError, match="no cluster 99"):
        designed.vote(99)


def test_library_file_roundtrip(designed, tmp_path):
    designed.vote(3, 4)
    designed.set_enabled(0, False)
    designed.add_candidate(designed.cluster(1).exemplar)
    path = designed.save(tmp_path / "lib.json")
    back = Library.load(path)
    assert back.robot == designed.robot
    assert [(c.id, c.votes, c.enabled, c.candidate) for c in back] == [
        (c.id, c.votes, c.enabled, c.candidate) for c in designed
    ]
    for a, b in zip(back, designed, strict=True):
        assert np.array_equal(a.exemplar.path, b.exemplar.path)
        assert np.allclose(a.spread, b.spread)
    assert back.provenance["history"][0]["action"] == "from-kinematics"
    doc = json.loads(path.read_text())
    assert doc["format"] == "mplog.library" and doc["version"] == 1


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.update(format="mplog.primitives"), "expected mplog.library"),
        (lambda d: d.update(version=99), "newer"),
        (lambda d: d.pop("clusters"), "no 'clusters'"),
        (lambda d: d.pop("robot"), "robot"),
        (lambda d: d["clusters"][0].pop("exemplar"), "malformed cluster"),
        (lambda d: d["clusters"][0]["exemplar"].update(dt=[0.2]), "K commands"),
        (lambda d: d["clusters"][1].update(id=0), "same id"),
        (lambda d: d["robot"]["kinematics"].update(wheel_radius=-1), "wheel_radius"),
    ],
)
def test_library_file_errors_are_one_line(designed, tmp_path, edit, message):
    doc = json.loads(designed.save(tmp_path / "lib.json").read_text())
    edit(doc)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=message) as info:
        Library.load(bad)
    assert "\n" not in str(info.value)


def test_truncated_library_file(designed, tmp_path):
    text = designed.save(tmp_path / "lib.json").read_text()
    (tmp_path / "cut.json").write_text(text[: len(text) // 2])
    with pytest.raises(InputError, match="not valid JSON"):
        Library.load(tmp_path / "cut.json")
