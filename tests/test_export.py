import json
import math

import numpy as np
import pytest

from mplog.errors import ConfigError, InputError
from mplog.primitives.cluster import ClusterSettings, build_library
from mplog.primitives.export import export_library, nav2_headings
from mplog.primitives.kinematic import designed_library
from mplog.primitives.library import Library
from mplog.robot import Robot
from mplog.sim.teleop_primitives import synthetic_teleop_primitives

RES = 0.05
TWO_PI = 2.0 * math.pi


@pytest.fixture(scope="module")
def learned() -> Library:
    return build_library(synthetic_teleop_primitives(duration=200.0, seed=0), ClusterSettings(clusters=20))


@pytest.fixture(scope="module")
def designed() -> Library:
    return designed_library(Robot.load("jackal"))


def read_mprim(path):
    """An .mprim reader written from SBPL's ReadMotionPrimitives (whitespace-separated tokens)."""
    tokens = path.read_text().split()
    pos = 0

    def expect(name):
        nonlocal pos
        assert tokens[pos] == name, f"expected {name} at token {pos}, got {tokens[pos]}"
        pos += 1

    def number(kind=int):
        nonlocal pos
        pos += 1
        return kind(tokens[pos - 1])

    expect("resolution_m:")
    res = number(float)
    expect("numberofangles:")
    angles = number()
    expect("totalnumberofprimitives:")
    total = number()
    prims = []
    for _ in range(total):
        expect("primID:")
        prim = {"id": number()}
        expect("startangle_c:")
        prim["start"] = number()
        expect("endpose_c:")
        prim["end"] = (number(), number(), number())
        expect("additionalactioncostmult:")
        prim["cost"] = number()
        expect("intermediateposes:")
        prim["poses"] = np.array([[number(float) for _ in range(3)] for _ in range(number())])
        prims.append(prim)
    assert pos == len(tokens), "nothing after the last primitive"
    return res, angles, prims


def _sbpl_disc_xy(x, cell):
    return int(x / cell) if x >= 0 else int(x / cell) - 1


def _sbpl_disc_theta(theta, n):
    bin_size = TWO_PI / n
    return int(((theta + bin_size / 2.0) % TWO_PI) / TWO_PI * n)


@pytest.mark.parametrize("which", ["learned", "designed"])
def test_sbpl_file_reads_back_with_sbpl_checks(which, request, tmp_path):
    library = request.getfixturevalue(which)
    report = export_library(library, tmp_path / "lib.mprim", "sbpl", RES, 16)
    res, angles, prims = read_mprim(tmp_path / "lib.mprim")
    assert res == RES and angles == 16 and len(prims) == report.primitives == report.exemplars * 16
    per_angle = len(prims) // 16
    for n, p in enumerate(prims):
        assert p["start"] == n // per_angle, "grouped by start angle"
        assert p["id"] == n % per_angle, "primID counts from 0 within each start angle"
        assert p["cost"] >= 1
        first, last = p["poses"][0], p["poses"][-1]
        assert np.allclose(first, [0.0, 0.0, p["start"] * TWO_PI / 16], atol=1e-4)
        # SBPL's own consistency check: the last pose, seen from the start cell's centre, is the end pose.
        ex, ey, et = p["end"]
        assert _sbpl_disc_xy(res / 2 + last[0], res) == ex and _sbpl_disc_xy(res / 2 + last[1], res) == ey
        assert _sbpl_disc_theta(last[2], 16) == et
        assert np.allclose(last[:2], [ex * res, ey * res], atol=1e-4)
        steps = np.hypot(*np.diff(p["poses"][:, :2], axis=0).T)
        assert steps.max() <= res + 1e-3, "poses no more than a cell apart"
    assert report.max_position_error <= 0.2 and report.max_heading_error <= math.pi / 16 + 1e-9


@pytest.mark.parametrize("which", ["learned", "designed"])
def test_nav2_file_reads_back_with_consistent_headings_and_indices(which, request, tmp_path):
    library = request.getfixturevalue(which)
    report = export_library(library, tmp_path / "lattice.json", "nav2", RES, 16)
    doc = json.loads((tmp_path / "lattice.json").read_text())
    assert set(doc) >= {"version", "date_generated", "lattice_metadata", "primitives"}
    meta = doc["lattice_metadata"]
    assert set(meta) >= {
        "motion_model",
        "turning_radius",
        "grid_resolution",
        "stopping_threshold",
        "num_of_headings",
        "heading_angles",
        "number_of_trajectories",
    }
    headings = np.array(meta["heading_angles"])
    assert meta["num_of_headings"] == len(headings) == 16 and meta["grid_resolution"] == RES
    assert np.all(np.diff(headings) > 0) and headings[0] == 0.0 and headings[-1] < TWO_PI
    assert headings[1] == pytest.approx(math.atan2(1, 2)) and headings[2] == pytest.approx(math.pi / 4)
    prims = doc["primitives"]
    assert meta["number_of_trajectories"] == len(prims) == report.primitives
    assert [p["trajectory_id"] for p in prims] == list(range(len(prims)))
    starts = [p["start_angle_index"] for p in prims]
    assert starts == sorted(starts) and set(starts) == set(range(16))
    assert len({starts.count(i) for i in range(16)}) == 1, "the same primitives at every start heading"
    enabled = {cid for cid, _ in library.enabled_exemplars()}
    for p in prims:
        poses = np.array(p["poses"])
        assert p["mplog_cluster_id"] in enabled
        assert np.all((poses[:, 2] >= 0.0) & (poses[:, 2] < TWO_PI))
        end = poses[-1]
        assert np.allclose(end[:2] / RES, np.round(end[:2] / RES), atol=1e-3), "ends on a grid point"
        assert end[2] == pytest.approx(headings[p["end_angle_index"]])
        turn = (headings[p["end_angle_index"]] - headings[p["start_angle_index"]] + math.pi) % TWO_PI - math.pi
        assert p["left_turn"] == (turn >= 0)
        if p["trajectory_length"] == 0.0:  # a turn in place starts at the origin, at the start heading
            assert np.allclose(poses[:, :2], 0.0)
            assert poses[0, 2] == pytest.approx(headings[p["start_angle_index"]])
        else:
            pts = np.vstack([[0.0, 0.0], poses[:, :2]])
            assert p["trajectory_length"] == pytest.approx(np.sum(np.hypot(*np.diff(pts, axis=0).T)), abs=1e-3)
            assert p["arc_length"] + p["straight_length"] == pytest.approx(p["trajectory_length"], abs=1e-4)
            assert np.hypot(*poses[0, :2]) <= RES + 1e-3, "the path starts at the origin"
    assert meta["turning_radius"] >= RES


def test_snapping_error_is_bounded_for_designed_primitives(designed, tmp_path):
    report = export_library(designed, tmp_path / "d.mprim", "sbpl", RES, 16)
    # Every designed end snaps to its nearest grid point and nearest of 16 uniform headings.
    assert report.max_position_error <= RES / math.sqrt(2) + 1e-9
    assert report.max_heading_error <= math.pi / 16 + 1e-9
    assert report.dropped == ()


def test_exemplars_that_snap_to_no_motion_are_left_out(designed, tmp_path):
    creep = designed_library(Robot.load("jackal"), speeds=(0.01, 0.5), turn_rates=(0.0,))
    report = export_library(creep, tmp_path / "c.json", "nav2", RES, 16)
    assert report.dropped == (0,) and report.exemplars == 1 and report.primitives == 16
    ids = {p["mplog_cluster_id"] for p in json.loads((tmp_path / "c.json").read_text())["primitives"]}
    assert ids == {1}


def test_export_errors(designed, tmp_path):
    with pytest.raises(ConfigError, match="use one of"):
        export_library(designed, tmp_path / "x", "ompl")
    with pytest.raises(ConfigError, match="multiple of 8"):
        nav2_headings(12)
    off = designed_library(Robot.load("jackal"), speeds=(0.5,), turn_rates=(0.0,))
    off.set_enabled(0, False)
    with pytest.raises(InputError, match="no enabled clusters"):
        export_library(off, tmp_path / "x.json", "nav2")
    assert not (tmp_path / "x.json").exists()
