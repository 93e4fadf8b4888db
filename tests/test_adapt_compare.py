"""``mplog bench adapt``'s parts: seeded doorway scenarios, fault families, the statistics, bad input."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from mplog.bench.adapt import FAMILIES, Outcome, compare_arms, doorway_world, draw_scenarios, summarize
from mplog.cli import main
from mplog.errors import ConfigError
from mplog.planning.costmap import Costmap
from mplog.primitives.library import Library
from mplog.robot import Robot


def test_scenarios_repeat_for_a_seed_and_are_reachable_for_the_robot() -> None:
    a, b = draw_scenarios(3, 5), draw_scenarios(3, 5)
    assert [(s.start, s.goal, s.faults, s.doorway) for s in a] == [(s.start, s.goal, s.faults, s.doorway) for s in b]
    assert [s.family for s in a] == [FAMILIES[0]] * 3 + [FAMILIES[1]] * 3
    assert draw_scenarios(3, 6)[0].start != a[0].start
    radius = Robot.load("jackal").footprint_radius
    for s in a:
        regions = Costmap.from_world(s.world, radius).region_at(np.array([s.start[:2], s.goal]))
        assert regions[0] > 0 and regions[0] == regions[1]
        assert 0.9 <= s.doorway[1] <= 1.1 and s.start[0] < 0 < s.goal[0]
    caps = [s.faults.left_speed_cap or s.faults.right_speed_cap for s in a]
    assert all(2.0 <= c <= 3.0 for c in caps[:3]) and all(3.0 <= c <= 4.0 for c in caps[3:])
    assert all(s.faults.payload_kg >= 10.0 for s in a[3:])


def test_a_narrow_doorway_is_not_drawn_into_a_scenario() -> None:
    """A 0.8 m doorway is too narrow for the 0.33 m disk plus the costmap's margin: the check that keeps draws."""
    costmap = Costmap.from_world(doorway_world(0.0, 0.8), Robot.load("jackal").footprint_radius)
    assert costmap.region_at([-2.0, 0.0]) != costmap.region_at([2.0, 0.0])


def _outcomes(arm: str, successes: list[bool]) -> list[Outcome]:
    return [Outcome(i, "f", arm, ok, ok, False, 0.1, 10.0, "goal reached", 0, 0) for i, ok in enumerate(successes)]


def test_summary_has_wilson_intervals_and_exact_mcnemar_against_no_adapt() -> None:
    reference = _outcomes("no-adapt", [False] * 6 + [True] * 4)
    better = _outcomes("adapt", [True] * 6 + [True] * 3 + [False])
    rows = {r.arm: r for r in summarize(reference + better)}
    assert (rows["adapt"].successes, rows["adapt"].runs) == (9, 10)
    assert rows["adapt"].interval == pytest.approx((0.5958, 0.9821), abs=1e-4)  # Wilson 95% for 9/10
    assert (rows["adapt"].wins, rows["adapt"].losses) == (6, 1)
    assert rows["adapt"].p_value == pytest.approx(2 * 8 / 128)  # two-sided binomial, 7 discordant pairs
    assert rows["no-adapt"].p_value == 1.0 and rows["no-adapt"].wins == rows["no-adapt"].losses == 0


def test_bad_arms_families_and_counts_are_one_line_errors(monkeypatch, capsys) -> None:
    library = Library(clusters=[], robot=Robot.load("jackal"))
    with pytest.raises(ConfigError, match="unknown arm"):
        compare_arms(library, draw_scenarios(1, 0), ["adapt", "dwa"])
    with pytest.raises(ConfigError, match="unknown fault family"):
        draw_scenarios(1, 0, ["flat tyre"])
    for bad, message in ((["--arms", "adapt,mppi"], "unknown arm"), (["--n", "-1"], "--n must be at least 1")):
        monkeypatch.setattr(sys, "argv", ["mplog", "bench", "adapt", *bad])
        with pytest.raises(SystemExit) as exit_info:
            main()
        err = capsys.readouterr().err
        assert exit_info.value.code == 2 and message in err and err.count("\n") == 1, err
