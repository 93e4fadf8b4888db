"""The paper's voting after each executed primitive (Section II-C), made sound for a library kept across runs.

After the robot ran a cluster's exemplar and its motion was observed:

1. **Consistent** with the exemplar (CCDMP): upvote the cluster.
2. **Inconsistent, and nothing of the same commands matches**: downvote the cluster and add a new candidate
   cluster made of the commands that were sent and the motion that was observed.
3. **Inconsistent, and a candidate matches** (CCCMP: a candidate born from *the same commands* whose end pose
   is within the candidate thresholds): downvote the cluster and upvote the candidate; the observation joins it.

Clusters that carry the same commands form a family: the cluster the commands came from (its root, from
clustering or design) and every cluster born from observing them (``Cluster.parent``). Beyond the paper:

- **A parent is never its own candidate.** Only clusters still flagged candidate are matched by CCCMP. A
  family's other clusters (the root, promoted candidates) are checked like what they are, with CCDMP:
  consistent, such a cluster is upvoted (case 4, **family cluster upvoted**), and a disabled one whose votes
  climb back to ``reenable_at`` is enabled again. A robot that recovers gets its old primitives back.
- **A family is never lost.** When a vote leaves a family with no enabled cluster, its best candidate (most
  votes, newest) is promoted: the commands stay plannable through what was last observed of them, and
  voting confirms or refutes that like any cluster.
- **Bounded.** Votes stay within ``[disable_at, vote_cap]``, so a disabled cluster can come back after a
  bounded number of consistent observations; a cluster keeps its ``member_cap`` newest members (the oldest
  evidence is aged out); a family keeps at most ``candidate_cap`` born clusters, forgetting the weakest
  (disabled first, then fewest votes, then oldest).

A candidate whose votes reach ``promote_at`` becomes a cluster the planner uses; a cluster whose votes
fall to ``disable_at`` is disabled. Votes are capped at ``vote_cap``, so a cluster that worked for a long
time can still be disabled within a few failures once the robot degrades. ``promote_at`` must not exceed
the downvotes that disable a fresh cluster (checked): a candidate gets its votes while a cluster of its
family is executed.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from enum import Enum
from typing import Any

import numpy as np

from mplog.adapt.consistency import ConsistencySettings, cccmp, ccdmp, end_pose_error
from mplog.defaults import DISABLE_AT, PROMOTE_AT, VOTE_CAP
from mplog.errors import ConfigError
from mplog.primitives.features import FeatureScales, feature_matrix
from mplog.primitives.library import Cluster, Library
from mplog.primitives.primitive import MotionPrimitive


class Case(str, Enum):
    CONSISTENT = "consistent"
    NEW_CANDIDATE = "new candidate"
    CANDIDATE_UPVOTED = "candidate upvoted"
    FAMILY_UPVOTED = "family cluster upvoted"
    """Inconsistent with the executed cluster but consistent with another (non-candidate) cluster of the
    same commands, typically the disabled parent of a promoted candidate."""


@dataclass(frozen=True)
class VotingSettings:
    upvote: int = 1
    """Votes a consistent motion adds to its cluster, or a matching one to its candidate."""
    downvote: int = 1
    """Votes an inconsistent motion takes from its cluster."""
    vote_cap: int = VOTE_CAP
    """Votes never rise above this."""
    disable_at: int = DISABLE_AT
    """A cluster whose votes fall to this (or below) is disabled."""
    promote_at: int = PROMOTE_AT
    """A candidate whose votes reach this is promoted to a cluster the planner uses (its birth counts one)."""
    reenable_at: int = 0
    """A disabled cluster whose votes climb back to this is enabled again (from ``disable_at``, two
    consistent observations with the defaults)."""
    member_cap: int = 30
    """Members a cluster keeps: the oldest are dropped first."""
    candidate_cap: int = 3
    """Clusters born from one family's commands (candidates and promoted ones) kept: the weakest go first."""

    def __post_init__(self) -> None:
        if self.upvote < 1 or self.downvote < 1:
            raise ConfigError(f"upvote and downvote must be at least 1, got {self.upvote} and {self.downvote}")
        if not self.disable_at < 0 < self.vote_cap:
            raise ConfigError(f"need disable_at < 0 < vote_cap, got {self.disable_at} and {self.vote_cap}")
        if not self.disable_at < self.reenable_at <= self.vote_cap:
            raise ConfigError(
                f"need disable_at < reenable_at <= vote_cap, got {self.disable_at}, {self.reenable_at}, {self.vote_cap}"
            )
        if self.member_cap < 1 or self.candidate_cap < 1:
            raise ConfigError(
                f"member_cap and candidate_cap must be at least 1, got {self.member_cap}, {self.candidate_cap}"
            )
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
    reenabled: bool = False
    """Whether this vote enabled a disabled family cluster again (case 4; ``candidate_id`` names it)."""
    revived_id: int | None = None
    """A candidate promoted because its family had no enabled cluster left."""
    forgotten: tuple[int, ...] = ()
    """Born clusters removed to keep the family within ``candidate_cap``."""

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
    """Apply the cases to ``library`` (in place) for an observation of cluster ``cluster_id``.

    ``observed`` holds the commands that were sent (the exemplar's) and the observed path relative to where
    the motion started.
    """
    consistency = consistency or ConsistencySettings()
    voting = voting or VotingSettings()
    cluster = library.cluster(cluster_id)
    error = end_pose_error(cluster.exemplar.end_pose, observed.end_pose)
    if ccdmp(cluster.exemplar.end_pose, observed.end_pose, consistency):
        votes = _add_votes(library, cluster_id, voting.upvote, voting)
        _add_member(library, cluster_id, observed, voting)
        return VoteOutcome(Case.CONSISTENT, cluster_id, votes, error)

    votes = _add_votes(library, cluster_id, -voting.downvote, voting)
    disabled = cluster.enabled and votes <= voting.disable_at
    if disabled:
        library.set_enabled(cluster_id, False)
    root = cluster.root
    forgotten: tuple[int, ...] = ()
    match = _matching_relative(library, cluster, observed, consistency)
    if match is None:
        matched = library.add_candidate(observed, parent=root)
        case = Case.NEW_CANDIDATE
        forgotten = _bound_family(library, root, voting, keep=(cluster_id, matched))
    else:
        matched = match.id
        _add_member(library, matched, observed, voting)
        case = Case.CANDIDATE_UPVOTED if match.candidate else Case.FAMILY_UPVOTED
    matched_votes = _add_votes(library, matched, voting.upvote, voting)
    best = library.cluster(matched)
    promoted = best.candidate and matched_votes >= voting.promote_at
    if promoted:
        library.promote(matched)
    reenabled = case is Case.FAMILY_UPVOTED and not best.enabled and matched_votes >= voting.reenable_at
    if reenabled:
        library.set_enabled(matched, True)
    revived = _revive(library, root)
    return VoteOutcome(
        case, cluster_id, votes, error, disabled, matched, matched_votes, promoted, reenabled, revived, forgotten
    )


def add_prediction(library: Library, root: int, predicted: MotionPrimitive, voting: VotingSettings) -> int:
    """A predicted cluster in place of ``root``, whose commands were never driven (``mplog.adapt.drive_model``):
    born like a candidate (one upvote) but promoted at once, the root disabled. Driving it then votes on it like
    any cluster: consistent confirms it, and a motion that matches the root instead brings the root back
    (case 4). Returns its id."""
    cid = library.add_candidate(predicted, parent=root)
    library.cluster(cid).votes = voting.upvote
    library.promote(cid)
    library.set_enabled(root, False)
    _bound_family(library, root, voting, keep=(cid,))
    return cid


def feature_distance(library: Library, a: MotionPrimitive, b: MotionPrimitive) -> float:
    """The clustering's feature distance between two MPs, with the library's feature scales."""
    scales = FeatureScales.from_dict(library.settings.get("scales") or {})
    features = feature_matrix([a, b], scales)
    return float(np.linalg.norm(features[0] - features[1]))


def _add_votes(library: Library, cluster_id: int, delta: int, voting: VotingSettings) -> int:
    votes = int(np.clip(library.vote(cluster_id, delta), voting.disable_at, voting.vote_cap))
    library.cluster(cluster_id).votes = votes
    return votes


def _add_member(library: Library, cluster_id: int, observed: MotionPrimitive, voting: VotingSettings) -> None:
    """The observation joins the cluster; beyond ``member_cap`` the oldest members are aged out."""
    cluster = library.cluster(cluster_id)
    library.add_member(cluster_id, observed, feature_distance(library, cluster.exemplar, observed))
    del cluster.members[: max(len(cluster.members) - voting.member_cap, 0)]


def _bound_family(library: Library, root: int, voting: VotingSettings, keep: tuple[int, ...]) -> tuple[int, ...]:
    """Forget the weakest born clusters of a family beyond ``candidate_cap``: disabled before enabled, then
    fewer votes, then older; never one in ``keep`` (the executed cluster and the newborn)."""
    born = [c for c in library.family(root) if c.parent is not None and c.id not in keep]
    excess = len(born) + sum(library.cluster(k).parent is not None for k in keep) - voting.candidate_cap
    victims = sorted(born, key=lambda c: (c.enabled, c.votes, c.id))[: max(excess, 0)]
    for c in victims:
        library.remove(c.id)
    return tuple(c.id for c in victims)


def _revive(library: Library, root: int) -> int | None:
    """If no cluster of the family is enabled, promote its best candidate (most votes, then newest)."""
    family = library.family(root)
    candidates = [c for c in family if c.candidate]
    if any(c.enabled for c in family) or not candidates:
        return None
    best = max(candidates, key=lambda c: (c.votes, c.id))
    library.promote(best.id)
    return best.id


def _matching_relative(
    library: Library, executed: Cluster, observed: MotionPrimitive, consistency: ConsistencySettings
) -> Cluster | None:
    """The family cluster (other than the executed one) the observation matches best, or None.

    Candidates are matched with CCCMP; the family's other clusters (its root, promoted candidates) with CCDMP,
    as what they are: a parent is never taken for a candidate of its own commands.
    """
    best, best_error = None, np.inf
    for c in library.family(executed.root):
        if c.id == executed.id:
            continue
        check = cccmp if c.candidate else ccdmp
        if not check(c.exemplar.end_pose, observed.end_pose, consistency):
            continue
        dxy, dyaw = end_pose_error(c.exemplar.end_pose, observed.end_pose)
        xy, yaw = (
            (consistency.candidate_xy, consistency.candidate_yaw) if c.candidate else (consistency.xy, consistency.yaw)
        )
        error = dxy / xy + dyaw / yaw
        if error < best_error:
            best, best_error = c, error
    return best
