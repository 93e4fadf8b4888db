"""``mplog bench plan``: the maps, libraries and queries it builds, the OMPL comparison, and that it runs and
reports (speed targets live in the bench, not here)."""

from __future__ import annotations

import json
import math
import sys
from dataclasses import asdict

import numpy as np
import pytest
from typer.testing import CliRunner

from mplog.bench.peers import compare_with_ompl
from mplog.bench.plan import (
    PlanBenchmark,
    QueryResult,
    Workload,
    _workload,
    headline,
    kinematic_library,
    large_optimum_costs,
    learned_library,
    random_queries,
    report_lines,
    run_queries,
    strewn_world,
    warehouse_world,
)
from mplog.cli import app
from mplog.io.jsonfile import dumps_line, read_document
from mplog.planning.astar import MotionPlanner, PlannerSettings
from mplog.planning.costmap import Costmap
from mplog.primitives.primitive import MotionPrimitive
from mplog.world import World

RADIUS = 0.33


@pytest.mark.parametrize("size", [10, 40, 160])
def test_kinematic_libraries_have_the_sizes_they_promise(size):
    pairs = kinematic_library(size)
    assert len(pairs) == size and [i for i, _ in pairs] == list(range(size))
    ends = np.array([p.end_pose for _, p in pairs])
    assert np.any(ends[:, 2] > 0.1) and np.any(ends[:, 2] < -0.1)  # turns both ways


@pytest.fixture(scope="module")
def learned10() -> list[tuple[int, MotionPrimitive]]:
    return learned_library(10)


@pytest.mark.parametrize("size", [10, 40])  # 200 takes about 5 s of clustering: the bench's, not a unit test's
def test_learned_libraries_are_about_the_size_asked_and_move_and_drift(size, learned10):
    pairs = learned10 if size == 10 else learned_library(size)
    assert abs(len(pairs) - size) <= max(2, size // 10)  # as many exemplars as affinity propagation found
    assert [i for i, _ in pairs] == list(range(len(pairs)))
    ends = np.array([p.end_pose for _, p in pairs])
    assert np.all((np.hypot(ends[:, 0], ends[:, 1]) > 0.05) | (np.abs(ends[:, 2]) > 0.2))
    straight = np.abs(ends[:, 2]) < 0.2
    assert np.all(ends[straight, 2] != 0.0)  # no primitive keeps its heading exactly, as logged ones do not


def test_the_learned_library_of_10_turns_both_ways_and_goes_straight(learned10):
    ends = np.array([p.end_pose for _, p in learned10])
    assert np.sum(ends[:, 2] > 0.3) >= 2 and np.sum(ends[:, 2] < -0.3) >= 2  # arcs or spins, left and right
    straight = (np.abs(ends[:, 2]) < 0.05) & (ends[:, 0] > 0.3) & (np.abs(ends[:, 1]) < 0.05)
    assert np.any(straight)


def test_the_learned_library_is_the_same_for_the_same_seed(learned10):
    again = learned_library(10, seed=0)
    assert [i for i, _ in again] == [i for i, _ in learned10]
    for (_, a), (_, b) in zip(again, learned10, strict=True):
        assert np.array_equal(a.path, b.path) and np.array_equal(a.commands, b.commands)


def _hand_made_workload() -> Workload:
    nan = float("nan")
    results = [
        QueryResult(cpu_ms=2.0, expansions=100, cost=1.0, length=1.0),  # 20 us per expansion
        QueryResult(cpu_ms=3.0, expansions=50, cost=1.0, length=1.0),  # 60
        QueryResult(cpu_ms=1.0, expansions=10, cost=1.0, length=1.0),  # 100
        QueryResult(cpu_ms=9.0, expansions=0, cost=nan, length=nan),  # failed: not counted
    ]
    return Workload("lab", "short", "designed", 40, results)


def test_time_per_expansion_is_the_median_over_found_plans_in_microseconds():
    w = _hand_made_workload()
    assert w.us_per_expansion == pytest.approx(60.0)
    assert math.isnan(Workload("lab", "short", "designed", 40, [w.results[-1]]).us_per_expansion)
    bench = PlanBenchmark(1, 1, PlannerSettings().to_dict(), [w], 100.0, "0.0 0.0 0.0")
    header, _, row = report_lines(bench)[2:5]
    column = [c.strip() for c in header.split("|")].index("us / expansion (found)")
    assert [c.strip() for c in row.split("|")][column] == "60.0"


def test_time_per_expansion_is_read_back_from_the_json_without_a_stored_field():
    w = _hand_made_workload()
    doc = json.loads(dumps_line(asdict(PlanBenchmark(1, 1, PlannerSettings().to_dict(), [w], 100.0, "0.0"))))
    assert "us_per_expansion" not in doc["workloads"][0]  # derived, so old documents read the same
    assert _workload(doc["workloads"][0]).us_per_expansion == pytest.approx(60.0)
    assert headline(doc).startswith("median CPU short 2.5-2.5 ms (1/4 failed)")


def test_strewn_worlds_are_seeded_and_as_dense_as_the_lab():
    a, b = strewn_world(20.0, seed=3), strewn_world(20.0, seed=3)
    assert a == b
    assert len(a.boxes) - 4 + len(a.cylinders) == 40  # four walls, one obstacle per 10 m2
    assert strewn_world(20.0, seed=4) != a


def test_the_warehouse_is_100_by_60_m_named_apart_from_world_files():
    w = warehouse_world()
    xmin, xmax, ymin, ymax = w.bounds
    assert xmax - xmin == pytest.approx(100.2) and ymax - ymin == pytest.approx(60.2)  # walls 0.1 m thick
    assert w.name == "warehouse-generated" and w == warehouse_world()


@pytest.fixture(scope="module")
def strewn() -> Costmap:
    return Costmap.from_world(strewn_world(10.0), RADIUS)


def test_random_queries_are_clear_apart_and_connected(strewn):
    queries = random_queries(strewn, 8, (3.0, 6.0), seed=2)
    assert len(queries) == 8 and queries == random_queries(strewn, 8, (3.0, 6.0), seed=2)
    for q in queries:
        assert 3.0 <= math.dist(q.start[:2], q.goal) <= 6.0
        assert strewn.clearance_at(q.start[:2]) >= RADIUS + 0.6 and strewn.clearance_at(q.goal) >= RADIUS + 0.6
        assert strewn.region_at(q.start[:2]) == strewn.region_at(q.goal) != 0


def test_queries_are_planned_replanned_and_checked_against_weight_1():
    lab = Costmap.from_world(World.load("lab"), RADIUS)
    lib = kinematic_library(40)
    queries = random_queries(lab, 3, (2.5, 4.5), seed=1)
    optimum = MotionPlanner(lib, lab, PlannerSettings(heuristic_weight=1.0))
    results = run_queries(MotionPlanner(lib, lab), queries, optimum, checked=2)
    assert all(np.isfinite(r.cost) and r.expansions > 0 and np.isfinite(r.replan_cpu_ms) for r in results)
    assert all(r.optimum_cost - 1e-9 <= r.cost <= 1.05 * r.optimum_cost + 1e-9 for r in results[:2])
    assert math.isnan(results[2].optimum_cost)


def test_large_maps_are_checked_against_weight_1_in_a_child_process():
    lab = Costmap.from_world(World.load("lab"), RADIUS)
    lib = kinematic_library(40)
    queries = random_queries(lab, 2, (2.5, 4.5), seed=1)
    plain = PlannerSettings(heuristic_weight=1.0, escalate_after=0)
    costs = large_optimum_costs(lib, lab, plain, queries)
    here = MotionPlanner(lib, lab, PlannerSettings(heuristic_weight=1.0, escalate_after=0, heuristic_cell=0.1))
    assert costs == [here.plan(q.start, q.goal).cost for q in queries]


def test_without_ompl_the_peer_columns_say_so(strewn, monkeypatch):
    monkeypatch.setitem(sys.modules, "ompl", None)  # import ompl now raises ImportError
    row = compare_with_ompl("strewn", strewn, random_queries(strewn, 1, (3.0, 6.0)), [])
    assert row["ompl"].startswith("absent") and "rrtconnect_ms" not in row


def test_ompl_paths_are_timed_and_checked_with_the_exact_rule(strewn):
    pytest.importorskip("ompl")
    queries = random_queries(strewn, 1, (3.0, 6.0), seed=5)
    row = compare_with_ompl("strewn", strewn, queries, [])
    for name in ("rrtconnect", "bitstar_first", "bitstar_1s"):
        assert row[f"{name}_solved"] == 1
        assert row[f"{name}_length"] >= math.dist(queries[0].start[:2], queries[0].goal) - 0.25
        assert 0 <= row[f"{name}_touching"] <= row[f"{name}_off_margin"] <= 1  # touching is also off the margin


@pytest.mark.slow
def test_bench_plan_runs_and_writes_its_figures(tmp_path):
    out, md = tmp_path / "bench.json", tmp_path / "bench.md"
    args = ["bench", "plan", "--pairs", "1", "--large-pairs", "1", "--checked", "1", "--checked-large", "0"]
    args += ["--max-expansions", "500"]
    result = CliRunner().invoke(app, [*args, "--output", str(out), "--markdown", str(md)])
    assert result.exit_code == 0, result.output
    lines = result.stdout.strip().splitlines()
    assert lines[0].startswith("1 seeded start/goal pairs per map (1 on the large ones)")
    assert md.read_text().splitlines() == lines
    doc = read_document(out, "bench_plan", 2)
    assert [(w["map_name"], w["library"], w["primitives"]) for w in doc["workloads"]][-4:] == [
        ("warehouse 100 x 60 m", "designed", 40),
        ("warehouse 100 x 60 m", "learned", 40),
        ("warehouse 100 x 60 m", "learned", 10),
        ("warehouse 100 x 60 m", "learned", 200),
    ]
    assert all(len(w["results"]) == 1 for w in doc["workloads"]) and doc["peak_rss_mb"] > 0
    # A fresh process per large map planned there and reported its peak: at least the imports and a costmap.
    peaks = doc["planning_peak_mb"]
    assert list(peaks) == ["strewn 50 m", "warehouse 100 x 60 m"] and all(mb > 50 for mb in peaks.values())
