"""The paper's voting rules on hand-made cases: the three cases, candidates, promotion, disabling, the cap."""

from __future__ import annotations

import numpy as np
import pytest
from planning_helpers import arc

from mplog.adapt.consistency import ConsistencySettings, ccdmp, end_pose_error
from mplog.adapt.voting import Case, VotingSettings, vote
from mplog.errors import ConfigError
from mplog.primitives.library import Library
from mplog.primitives.primitive import MotionPrimitive
from mplog.robot import Robot

CHECK = ConsistencySettings(xy=0.05, yaw=0.1, candidate_xy=0.05, candidate_yaw=0.1)


def _library() -> Library:
    """Two clusters: straight at 0.5 m/s (id 0) and a left arc (id 1), one second each."""
    library = Library(clusters=[], robot=Robot.load("jackal"), kind="designed")
    library.add_cluster(arc(0.5, 0.0))
    library.add_cluster(arc(0.5, 1.0))
    return library


def _observed(
    of: MotionPrimitive, dx: float = 0.0, dy: float = 0.0, dyaw: float = 0.0, t: float = float("nan")
) -> MotionPrimitive:
    """The commands of ``of`` with its path bent so that the end is off by (dx, dy, dyaw), growing linearly."""
    grow = np.linspace(0.2, 1.0, of.samples)[:, None]
    path = of.path + grow * np.array([dx, dy, dyaw])
    return MotionPrimitive(of.commands, of.dt, path, source="observed", start_time=t)


VEER = {"dx": -0.15, "dy": 0.2, "dyaw": 0.6}
"""A capped side: the straight primitive veers left."""


def _degraded_library() -> Library:
    """Cluster 0 disabled after two alike failures, its candidate 2 promoted in its place."""
    library = _library()
    for _ in range(2):
        vote(library, 0, _observed(library.cluster(0).exemplar, **VEER), CHECK)
    assert not library.cluster(0).enabled and library.cluster(2).enabled and library.cluster(2).parent == 0
    return library


def test_case_1_consistent_upvotes_the_cluster() -> None:
    library = _library()
    outcome = vote(library, 0, _observed(library.cluster(0).exemplar, dx=-0.03, dyaw=0.05), CHECK)
    assert outcome.case is Case.CONSISTENT
    assert library.cluster(0).votes == 1 and outcome.votes == 1
    assert len(library.cluster(0).members) == 2  # the exemplar and the observation
    assert outcome.candidate_id is None and not library.candidates()
    assert outcome.error == pytest.approx((0.03, 0.05))


def test_case_2_inconsistent_and_no_candidate_adds_one() -> None:
    library = _library()
    exemplar = library.cluster(0).exemplar
    observed = _observed(exemplar, dx=-0.15, dy=0.2, dyaw=0.6)  # a capped side: it veered
    outcome = vote(library, 0, observed, CHECK)
    assert outcome.case is Case.NEW_CANDIDATE
    assert library.cluster(0).votes == -1 and library.cluster(0).enabled  # one failure does not disable
    (candidate,) = library.candidates()
    assert outcome.candidate_id == candidate.id == 2
    assert candidate.votes == 1 and not candidate.enabled  # born from one observation, not yet planned with
    np.testing.assert_array_equal(candidate.exemplar.commands, exemplar.commands)  # the commands sent
    np.testing.assert_allclose(candidate.exemplar.path, observed.path)  # the motion observed


def test_case_3_inconsistent_and_matching_candidate_upvotes_promotes_and_disables() -> None:
    library = _library()
    exemplar = library.cluster(0).exemplar
    vote(library, 0, _observed(exemplar, dx=-0.15, dy=0.2, dyaw=0.6), CHECK)
    outcome = vote(library, 0, _observed(exemplar, dx=-0.13, dy=0.22, dyaw=0.55), CHECK)  # again, nearly alike
    assert outcome.case is Case.CANDIDATE_UPVOTED and outcome.candidate_id == 2
    assert library.cluster(2).votes == 2 and outcome.promoted
    assert library.cluster(2).enabled and not library.cluster(2).candidate
    assert library.cluster(0).votes == -2 and outcome.disabled and not library.cluster(0).enabled
    assert [cid for cid, _ in library.enabled_exemplars()] == [1, 2]
    assert len(library.cluster(2).members) == 2


def test_an_unlike_observation_is_not_matched_to_a_candidate() -> None:
    library = _library()
    exemplar = library.cluster(0).exemplar
    vote(library, 0, _observed(exemplar, dx=-0.15, dy=0.2, dyaw=0.6), CHECK)
    outcome = vote(library, 0, _observed(exemplar, dx=-0.15, dy=-0.2, dyaw=-0.6), CHECK)  # veered the other way
    assert outcome.case is Case.NEW_CANDIDATE and outcome.candidate_id == 3
    assert [c.parent for c in library.candidates()] == [0]  # candidate 2 waits, born from cluster 0's commands
    # The parent is disabled with no candidate promoted: its commands come back through the newest observation.
    assert outcome.disabled and outcome.revived_id == 3 and library.cluster(3).enabled


def test_candidates_of_other_commands_are_not_matched() -> None:
    """CCCMP compares with candidates made of the same commands only, however alike the motions."""
    library = _library()
    straight, arc_left = library.cluster(0).exemplar, library.cluster(1).exemplar
    vote(library, 1, _observed(arc_left, dx=-0.2), CHECK)  # candidate 2: the arc's commands
    # The straight primitive's observation ends where candidate 2 does, but was driven by other commands.
    bent = MotionPrimitive(straight.commands, straight.dt, library.cluster(2).exemplar.path, source="observed")
    outcome = vote(library, 0, bent, CHECK)
    assert outcome.case is Case.NEW_CANDIDATE and outcome.candidate_id == 3


def test_promoted_candidate_is_voted_like_any_cluster() -> None:
    library = _library()
    exemplar = library.cluster(0).exemplar
    for _ in range(2):
        vote(library, 0, _observed(exemplar, dx=-0.15, dy=0.2, dyaw=0.6), CHECK)
    promoted = library.cluster(2).exemplar
    outcome = vote(library, 2, _observed(promoted, dx=0.01), CHECK)
    assert outcome.case is Case.CONSISTENT and library.cluster(2).votes == 3


def test_votes_are_capped_so_a_proven_cluster_can_still_be_disabled() -> None:
    library = _library()
    exemplar = library.cluster(0).exemplar
    settings = VotingSettings(vote_cap=3, disable_at=-2, promote_at=2)
    for _ in range(10):
        vote(library, 0, _observed(exemplar), CHECK, settings)
    assert library.cluster(0).votes == 3
    failures = 0
    while library.cluster(0).enabled:
        vote(library, 0, _observed(exemplar, dy=0.3, dyaw=0.8), CHECK, settings)
        failures += 1
    assert failures == 5  # 3 -> -2


def test_ccdmp_thresholds_both_apply() -> None:
    expected = np.array([0.5, 0.0, 0.0])
    assert ccdmp(expected, [0.5499, 0.0, 0.0], CHECK)
    assert not ccdmp(expected, [0.5501, 0.0, 0.0], CHECK)
    assert ccdmp(expected, [0.5, 0.0, 0.0999], CHECK)
    assert not ccdmp(expected, [0.5, 0.0, -0.1001], CHECK)
    assert end_pose_error([0, 0, 3.1], [0, 0, -3.1]) == pytest.approx((0.0, 2 * np.pi - 6.2))  # wraps


def test_settings_that_could_never_promote_are_refused() -> None:
    with pytest.raises(ConfigError, match="never be"):
        VotingSettings(promote_at=3, disable_at=-2)
    with pytest.raises(ConfigError):
        VotingSettings(disable_at=0)
    with pytest.raises(ConfigError):
        ConsistencySettings(xy=0.0)


def test_a_parent_is_never_its_own_candidate() -> None:
    """Driving the promoted child inconsistently with both it and its parent makes a new candidate of the family;
    the parent (same commands, disabled) is not matched as a candidate and gets no votes."""
    library = _degraded_library()
    outcome = vote(library, 2, _observed(library.cluster(0).exemplar, dy=-0.3, dyaw=-0.7), CHECK)
    assert outcome.case is Case.NEW_CANDIDATE and outcome.candidate_id == 3
    assert library.cluster(3).parent == 0 and library.cluster(3).candidate  # the root of the family, not 2
    assert library.cluster(0).votes == -2 and not library.cluster(0).candidate and len(library.cluster(0).members) == 1


def test_a_disabled_cluster_comes_back_when_its_motion_is_observed_again() -> None:
    """The robot recovers: the promoted child's commands again move as the parent promised."""
    library = _degraded_library()
    healthy = library.cluster(0).exemplar
    first = vote(library, 2, _observed(healthy, dx=0.01), CHECK)
    assert first.case is Case.FAMILY_UPVOTED and first.candidate_id == 0 and first.candidate_votes == -1
    assert not first.reenabled and not library.cluster(0).enabled
    second = vote(library, 2, _observed(healthy, dx=-0.01), CHECK)
    assert second.reenabled and library.cluster(0).enabled and library.cluster(0).votes == 0
    assert not library.cluster(0).candidate and len(library.cluster(0).members) == 3
    assert library.cluster(2).votes == 0  # the child lost two votes (2 -> 0) and is still enabled


def test_votes_stay_above_the_disabling_floor() -> None:
    """However long a disabled cluster was failing, a bounded number of consistent observations brings it back."""
    library = _degraded_library()
    for _ in range(5):
        vote(library, 0, _observed(library.cluster(0).exemplar, **VEER), CHECK)
    assert library.cluster(0).votes == VotingSettings().disable_at


def test_members_are_capped_and_the_oldest_aged_out() -> None:
    library = _library()
    settings = VotingSettings(member_cap=4)
    for t in range(10):
        vote(library, 0, _observed(library.cluster(0).exemplar, dx=0.01, t=float(t)), CHECK, settings)
    assert [m.start_time for m in library.cluster(0).members] == [6.0, 7.0, 8.0, 9.0]


def test_a_family_keeps_at_most_candidate_cap_born_clusters_and_ids_are_never_reused() -> None:
    library = _library()
    settings = VotingSettings(candidate_cap=2)
    exemplar = library.cluster(0).exemplar
    seen: set[int] = set()
    for k in range(6):  # six unlike failures of the same commands, each its own candidate
        executed = max((c for c in library.family(0) if c.enabled), key=lambda c: c.id).id
        outcome = vote(library, executed, _observed(exemplar, dy=0.12 * (k + 1), dyaw=0.25 * (k + 1)), CHECK, settings)
        assert outcome.case is Case.NEW_CANDIDATE and outcome.candidate_id not in seen
        seen.add(outcome.candidate_id)
        born = [c for c in library.family(0) if c.parent is not None]
        assert len(born) <= 2 and outcome.candidate_id in {c.id for c in born}
    assert len(library) == 2 + 2 and library.cluster(1).enabled  # other families untouched
    assert sorted(seen) == list(range(2, 8))
    back = Library.from_dict(library.to_dict())
    assert back.next_id == 8 and [c.parent for c in back.family(0)] == [None, 0, 0]


def test_reenabling_settings_are_checked() -> None:
    with pytest.raises(ConfigError, match="reenable_at"):
        VotingSettings(reenable_at=-2)
    with pytest.raises(ConfigError, match="member_cap"):
        VotingSettings(member_cap=0)
