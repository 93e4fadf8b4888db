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


def _observed(of: MotionPrimitive, dx: float = 0.0, dy: float = 0.0, dyaw: float = 0.0) -> MotionPrimitive:
    """The commands of ``of`` with its path bent so that the end is off by (dx, dy, dyaw), growing linearly."""
    grow = np.linspace(0.2, 1.0, of.samples)[:, None]
    return MotionPrimitive(of.commands, of.dt, of.path + grow * np.array([dx, dy, dyaw]), source="observed")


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
    assert len(library.candidates()) == 2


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
