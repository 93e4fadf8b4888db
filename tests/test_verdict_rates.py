"""mplog bench verdict: how verdicts are counted (right, inconclusive, false alarm, miss, confusion), end to end."""

from __future__ import annotations

import json

from mplog.bench.verdict import Outcome, rate_table
from mplog.report.verdict import Finding, Unknown, Verdict


def _v(findings=(), unknowns=()) -> Verdict:
    return Verdict(bool(findings), "", tuple(findings), "reference log", tuple(unknowns))


def _f(kind: str, side: str = "") -> Finding:
    return Finding(kind, side, "", 0.0, 0.0)


def test_each_kind_of_outcome():
    def kind(condition, verdict, baseline="reference"):
        return Outcome(60.0, condition, 0, baseline, verdict).kind

    assert kind("healthy", _v()) == "right"
    assert kind("healthy", _v(unknowns=[Unknown("radius_ratio", "", "")])) == "inconclusive"
    assert kind("healthy", _v([_f("radius_ratio", "left")])) == "false alarm"
    assert kind("left cap 5", _v([_f("speed_cap", "left")])) == "right"
    assert kind("right cap 3.5", _v([_f("speed_cap", "right"), _f("radius_ratio", "left")])) == "confusion"
    assert kind("left tyres 0.93", _v([_f("radius_ratio", "left"), _f("speed_gain")])) == "right"
    assert kind("left cap 5", _v(unknowns=[Unknown("speed_cap", "left", "")])) == "inconclusive"
    assert kind("left cap 5", _v(unknowns=[Unknown("speed_cap", "right", "")])) == "miss"
    assert kind("left cap 5", _v()) == "miss"
    assert kind("payload 15 kg", _v(), baseline="nominal") == "inconclusive", "the track needs a reference"
    assert kind("payload 15 kg", _v()) == "miss"


def test_the_table_counts_per_length_and_baseline():
    outcomes = [
        Outcome(20.0, "healthy", 0, "nominal", _v()),
        Outcome(20.0, "healthy", 1, "nominal", _v([_f("speed_gain")])),
        Outcome(20.0, "left cap 5", 100, "nominal", _v()),
    ]
    rows = rate_table(outcomes)
    assert rows[2] == "| 20 s | nominal | 2 healthy | 1 | 0 | 1 | 0 | 0 |"
    assert rows[3] == "| 20 s | nominal | 1 faulty | 0 | 0 | 0 | 1 | 0 |"


def test_the_command_end_to_end_and_its_cache(tmp_path, mplog):
    args = ["bench", "verdict", "--durations", "15", "--count", "1", "--bootstrap", "10", "--workdir", tmp_path / "w"]
    code, out, err = mplog(*args, "--output", tmp_path / "v.json")
    assert code == 0, err
    assert "| 15 s | nominal | 1 healthy |" in out and "| 15 s | reference | 1 faulty |" in out
    doc = json.loads((tmp_path / "v.json").read_text())
    assert doc["format"] == "mplog.bench_verdict" and len(doc["verdicts"]) == 4
    assert {v["condition"] for v in doc["verdicts"]} == {"healthy", "left cap 5"}
    assert len(list((tmp_path / "w").glob("*.pkl"))) == 3, "the reference, the healthy and the faulty log"
    code, again, _ = mplog(*args)
    assert code == 0 and again.splitlines()[:6] == out.splitlines()[:6]
