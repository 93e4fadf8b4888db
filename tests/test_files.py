import json

import numpy as np
import pytest

from mplog.errors import InputError
from mplog.io.atomic import atomic_path
from mplog.io.jsonfile import read_document, write_document
from mplog.primitives.primitive import MotionPrimitive, load_primitives, save_primitives
from mplog.timeseries import Commands, Trajectory


def test_versioned_documents(tmp_path):
    p = write_document(tmp_path / "x.json", "thing", 2, {"a": np.float32(1.5), "b": np.arange(3), "c": float("nan")})
    doc = read_document(p, "thing", 2)
    assert doc["a"] == 1.5 and doc["b"] == [0, 1, 2] and doc["c"] is None
    with pytest.raises(InputError, match=r"expected mplog\.other"):
        read_document(p, "other", 1)
    with pytest.raises(InputError, match="newer"):
        read_document(p, "thing", 1)
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(InputError, match="not valid JSON"):
        read_document(tmp_path / "bad.json", "thing", 1)
    with pytest.raises(InputError, match="no such file"):
        read_document(tmp_path / "none.json", "thing", 1)


def test_atomic_write_keeps_old_file_on_failure(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]


def test_primitives_roundtrip(tmp_path):
    mp = MotionPrimitive(
        commands=np.array([[0.5, 0.1]] * 5),
        dt=np.full(5, 0.2),
        path=np.cumsum(np.array([[0.1, 0.0, 0.02]] * 5), axis=0),
        source="bag.mcap",
        start_time=12.5,
        start_pose=(1.0, 2.0, 0.3),
    )
    save_primitives(tmp_path / "p.json", [mp], {"bag": "bag.mcap"})
    prims, meta = load_primitives(tmp_path / "p.json")
    assert meta == {"bag": "bag.mcap"}
    assert np.array_equal(prims[0].path, mp.path) and prims[0].start_pose == mp.start_pose
    assert prims[0].duration == pytest.approx(1.0)
    assert mp.path_length() == pytest.approx(0.5)
    doc = json.loads((tmp_path / "p.json").read_text())
    doc["primitives"][0]["dt"] = [0.2] * 4
    (tmp_path / "q.json").write_text(json.dumps(doc))
    with pytest.raises(InputError, match="K commands"):
        load_primitives(tmp_path / "q.json")


def test_timeseries_validation_and_interpolation():
    with pytest.raises(InputError, match="backwards"):
        Trajectory(np.array([0.0, 1.0, 0.5]), np.zeros((3, 3)))
    traj = Trajectory(np.array([0.0, 1.0]), np.array([[0, 0, 3.0], [1, 0, -3.0]]))
    mid = traj.interpolate(np.array([0.5]))[0]
    assert mid[0] == pytest.approx(0.5)
    assert abs(abs(mid[2]) - np.pi) < 1e-9, "yaw is interpolated through +-pi, not through 0"
    cmds = Commands(np.array([1.0, 2.0]), np.array([0.5, 0.0]), np.array([0.1, 0.2]))
    assert np.allclose(cmds.at(np.array([0.5, 1.5, 3.0])), [[0, 0], [0.5, 0.1], [0.0, 0.2]])
    with pytest.raises(InputError, match="NaN"):
        Commands(np.array([0.0]), np.array([np.nan]), np.array([0.0]))
