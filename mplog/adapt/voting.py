"""The paper's voting after each executed primitive (Section II-C): three cases, candidates, promotion, disabling.

After the robot ran a cluster's exemplar and its motion was observed:

1. **Consistent** with the exemplar (CCDMP): upvote the cluster.
2. **Inconsistent, and no candidate matches**: downvote the cluster and add a new candidate cluster made
   of the commands that were sent and the motion that was observed.
3. **Inconsistent, and a candidate matches** (CCCMP: a cluster born from an observation of *the same
   commands* whose end pose is within the candidate thresholds): downvote the cluster and upvote the
   candidate; the observation joins it as a member.

A candidate whose votes reach ``promote_at`` becomes a cluster the planner uses; a cluster whose votes
fall to ``disable_at`` is disabled. Votes are capped at ``vote_cap``, so a cluster that worked for a long
time can still be disabled within a few failures once the robot degrades.

Only the exemplar's commands are ever executed, so a candidate gets votes only while its parent is still
enabled and planned: promotion needs ``promote_at`` matching observations before the parent is disabled,
which is why ``promote_at`` must not exceed the downvotes that disable a fresh cluster (checked).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from enum import Enum
from typing import Any

import numpy as np

from mplog.adapt.consistency import ConsistencySettings, cccmp, ccdmp, end_pose_error
from mplog.errors import ConfigError
from mplog.primitives.features import FeatureScales, feature_matrix
from mplog.primitives.library import Library
from mplog.primitives.primitive import MotionPrimitive


class Case(str, Enum):
    CONSISTENT = "consistent"
    NEW_CANDIDATE = "new candidate"
    CANDIDATE_UPVOTED = "candidate upvoted"


@dataclass(frozen=True)
class VotingSettings:
    upvote: int = 1
    """Votes a consistent motion adds to its cluster, or a matching one to its candidate."""
    downvote: int = 1
    """Votes an inconsistent motion takes from its cluster."""
    vote_cap: int = 3
    """Votes never rise above this."""
    disable_at: int = -2
    """A cluster whose votes fall to this (or below) is disabled."""
    promote_at: int = 2
    """A candidate whose votes reach this is promoted to a cluster the planner uses (its birth counts one)."""

    def __post_init__(self) -> None:
        if self.upvote < 1 or self.downvote < 1:
            raise ConfigError(f"upvote and downvote must be at least 1, got {self.upvote} and {self.downvote}")
        if not self.disable_at < 0 < self.vote_cap:
            raise ConfigError(f"need disable_at < 0 < vote_cap, got {self.disable_at} and {self.vote_cap}")
        if self.promote_at < self.upvote:
            raise ConfigError(f"promote_at {self.promote_at} is below one upvote ({self.upvote})")
        failures_to_disable = -(self.disable_at // self.downvote)  # ceil(-disable_at / downvote)
        matches_to_promote = -(-self.promote_at // self.upvote)
        if matches_to_promote > failures_to_disable:
            raise ConfigError(
                f"a candidate needs {matches_to_promote} matching observations to be promoted but its parent is "
                f"disabled after {failures_to_disable} failures, so it could never be: lower promote_at or disable_at"
            )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class VoteOutcome:
    """What one observation did to the library."""

    case: Case
    cluster_id: int
    votes: int
    """The executed cluster's votes after this vote."""
    error: tuple[float, float]
    """End-pose error (m, rad) of the observation against the executed exemplar."""
    disabled: bool = False
    """Whether this vote disabled the executed cluster."""
    candidate_id: int | None = None
    """The candidate born or upvoted (cases 2 and 3)."""
    candidate_votes: int | None = None
    promoted: bool = False
    """Whether this vote promoted the candidate."""

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["case"] = self.case.value
        return d


def vote(
    library: Library,
    cluster_id: int,
    observed: MotionPrimitive,
    consistency: ConsistencySettings | None = None,
    voting: VotingSettings | None = None,
) -> VoteOutcome:
    """Apply the three cases to ``library`` (in place) for an observation of cluster ``cluster_id``.

    ``observed`` holds the commands that were sent (the exemplar's) and the observed path relative to where
    the motion started.
    """
    consistency = consistency or ConsistencySettings()
    voting = voting or VotingSettings()
    cluster = library.cluster(cluster_id)
    error = end_pose_error(cluster.exemplar.end_pose, observed.end_pose)
    if ccdmp(cluster.exemplar.end_pose, observed.end_pose, consistency):
        votes = _add_votes(library, cluster_id, voting.upvote, voting)
        library.add_member(cluster_id, observed, feature_distance(library, cluster.exemplar, observed))
        return VoteOutcome(Case.CONSISTENT, cluster_id, votes, error)

    votes = _add_votes(library, cluster_id, -voting.downvote, voting)
    disabled = cluster.enabled and votes <= voting.disable_at
    if disabled:
        library.set_enabled(cluster_id, False)
    match = _matching_candidate(library, cluster_id, observed, consistency)
    if match is None:
        candidate = library.add_candidate(observed)
        case = Case.NEW_CANDIDATE
    else:
        candidate = match
        library.add_member(candidate, observed, feature_distance(library, library.cluster(match).exemplar, observed))
        case = Case.CANDIDATE_UPVOTED
    candidate_votes = _add_votes(library, candidate, voting.upvote, voting)
    promoted = library.cluster(candidate).candidate and candidate_votes >= voting.promote_at
    if promoted:
        library.promote(candidate)
    return VoteOutcome(case, cluster_id, votes, error, disabled, candidate, candidate_votes, promoted)


def feature_distance(library: Library, a: MotionPrimitive, b: MotionPrimitive) -> float:
    """The clustering's feature distance between two MPs, with the library's feature scales."""
    scales = FeatureScales.from_dict(library.settings.get("scales") or {})
    features = feature_matrix([a, b], scales)
    return float(np.linalg.norm(features[0] - features[1]))


def _add_votes(library: Library, cluster_id: int, delta: int, voting: VotingSettings) -> int:
    votes = min(library.vote(cluster_id, delta), voting.vote_cap)
    library.cluster(cluster_id).votes = votes
    return votes


def _matching_candidate(
    library: Library, parent: int, observed: MotionPrimitive, consistency: ConsistencySettings
) -> int | None:
    """The closest cluster born from an observation of the same commands that the observation matches.

    Born-from-observation clusters are the candidates and the candidates already promoted; they are told
    by their exemplar's commands being exactly those sent (the exemplar's, copied).
    """
    best, best_error = None, np.inf
    for c in library.clusters:
        if c.id == parent or c.exemplar.commands.shape != observed.commands.shape:
            continue
        same = np.array_equal(c.exemplar.commands, observed.commands) and np.array_equal(c.exemplar.dt, observed.dt)
        if not same or not cccmp(c.exemplar.end_pose, observed.end_pose, consistency):
            continue
        dxy, dyaw = end_pose_error(c.exemplar.end_pose, observed.end_pose)
        error = dxy / consistency.candidate_xy + dyaw / consistency.candidate_yaw
        if error < best_error:
            best, best_error = c.id, error
    return best
