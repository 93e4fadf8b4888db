"""The motion primitive library: the file every step after clustering reads and updates.

A library is a list of clusters. Each cluster has an id that never changes (plans and votes refer
to it), an exemplar (a real MP the planner executes), its members (where each came from, where it
ended and how far it is from the exemplar), votes, and two flags: ``enabled`` (the planner may use
it) and ``candidate`` (added while driving from an observed MP, waiting for enough votes to be
promoted). The library also carries the robot it describes and its provenance (the logs, their
time spans, the settings used, and a history of what was done to it).

This module holds the data and plain operations on it; the rules deciding when to vote, promote
or disable belong to the adaptive planner (``mplog.adapt``).

File: versioned JSON, ``{"format": "mplog.library", "version": 1, ...}``.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from mplog.errors import InputError, MplogError
from mplog.geometry import FloatArray, wrap_angle
from mplog.io.jsonfile import read_document, write_document
from mplog.primitives.primitive import MotionPrimitive
from mplog.robot import Robot

LIBRARY_FORMAT_VERSION = 1


def source_record(path: str | Path, primitives: Sequence[MotionPrimitive], metadata: dict[str, Any]) -> dict[str, Any]:
    """Provenance of one primitives file: its path, the bag it was cut from, the MPs and their time span."""
    starts = [mp.start_time for mp in primitives if np.isfinite(mp.start_time)]
    ends = [mp.start_time + mp.duration for mp in primitives if np.isfinite(mp.start_time)]
    return {
        "primitives_file": str(path),
        "bag": metadata.get("bag", ""),
        "primitives": len(primitives),
        "start_time": min(starts, default=float("nan")),
        "end_time": max(ends, default=float("nan")),
    }


@dataclass(frozen=True)
class Member:
    """One MP of a cluster, kept as a reference to its log rather than in full."""

    source: str
    """The log (bag) the MP was cut from, or how it was made."""
    start_time: float
    """When it started in that log's clock (seconds); NaN when unknown."""
    end_pose: tuple[float, float, float]
    """Where it ended, relative to its start pose (x, y, yaw)."""
    distance: float
    """Feature distance to the cluster's exemplar (see ``mplog.primitives.features``)."""

    @classmethod
    def of(cls, mp: MotionPrimitive, distance: float) -> Member:
        x, y, yaw = (float(v) for v in mp.end_pose)
        return cls(source=mp.source, start_time=mp.start_time, end_pose=(x, y, yaw), distance=float(distance))

    def to_dict(self) -> dict[str, Any]:
        return {
            "source": self.source,
            "start_time": self.start_time,
            "end_pose": list(self.end_pose),
            "distance": self.distance,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Member:
        start_time = d.get("start_time")
        x, y, yaw = (float(v) for v in d["end_pose"])
        return cls(
            source=str(d.get("source", "")),
            start_time=float("nan") if start_time is None else float(start_time),
            end_pose=(x, y, yaw),
            distance=float(d["distance"]),
        )


@dataclass
class Cluster:
    """A group of similar MPs represented by one of them, the exemplar."""

    id: int
    exemplar: MotionPrimitive
    members: list[Member] = field(default_factory=list)
    votes: int = 0
    enabled: bool = True
    candidate: bool = False
    parent: int | None = None
    """For a cluster born while driving: the cluster whose commands were sent (a family shares one root); None
    for a cluster from clustering or design."""

    @property
    def root(self) -> int:
        """The cluster whose commands this one carries: its parent, or itself."""
        return self.id if self.parent is None else self.parent

    @property
    def spread(self) -> FloatArray:
        """RMS deviation (x m, y m, yaw rad) of the members' end poses from the exemplar's end pose."""
        if not self.members:
            return np.zeros(3)
        ends = np.array([m.end_pose for m in self.members])
        dev = ends - self.exemplar.end_pose
        dev[:, 2] = wrap_angle(dev[:, 2])
        return np.sqrt(np.mean(dev**2, axis=0))

    @property
    def max_distance(self) -> float:
        """The largest feature distance of a member to the exemplar."""
        return max((m.distance for m in self.members), default=0.0)

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "enabled": self.enabled,
            "candidate": self.candidate,
            "votes": self.votes,
            "parent": self.parent,
            "spread": self.spread,
            "exemplar": self.exemplar.to_dict(),
            "members": [m.to_dict() for m in self.members],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Cluster:
        # The spread is written for other tools to read; here it is recomputed from the members.
        return cls(
            id=int(d["id"]),
            exemplar=MotionPrimitive.from_dict(d["exemplar"]),
            members=[Member.from_dict(m) for m in d.get("members", [])],
            votes=int(d.get("votes", 0)),
            enabled=bool(d.get("enabled", True)),
            candidate=bool(d.get("candidate", False)),
            parent=None if d.get("parent") is None else int(d["parent"]),
        )


@dataclass
class Library:
    """Clusters of MPs for one robot, with where they came from."""

    clusters: list[Cluster]
    robot: Robot
    kind: str = "learned"
    """``learned`` (clustered from logs) or ``designed`` (forward kinematics of the nominal model)."""
    settings: dict[str, Any] = field(default_factory=dict)
    """How it was made: the clustering settings, or the designed grid."""
    provenance: dict[str, Any] = field(default_factory=dict)
    """``sources`` (each log: path, bag, time span, MP count) and ``history`` (one entry per change)."""

    def __post_init__(self) -> None:
        ids = [c.id for c in self.clusters]
        if len(set(ids)) != len(ids):
            raise InputError("library has clusters with the same id")

    def __len__(self) -> int:
        return len(self.clusters)

    def __iter__(self) -> Iterator[Cluster]:
        return iter(self.clusters)

    # --- what planners read -------------------------------------------------------------------

    def cluster(self, cluster_id: int) -> Cluster:
        """The cluster with this id; an MplogError if there is none."""
        for c in self.clusters:
            if c.id == cluster_id:
                return c
        raise MplogError(f"library has no cluster {cluster_id}")

    def enabled_exemplars(self) -> list[tuple[int, MotionPrimitive]]:
        """(cluster id, exemplar) of every enabled cluster, in id order: the primitives a planner uses."""
        return [(c.id, c.exemplar) for c in sorted(self.clusters, key=lambda c: c.id) if c.enabled]

    def candidates(self) -> list[Cluster]:
        """The candidate clusters, in id order."""
        return [c for c in sorted(self.clusters, key=lambda c: c.id) if c.candidate]

    @property
    def next_id(self) -> int:
        """The id a new cluster gets: never one a removed cluster had (``provenance["last_removed_id"]``)."""
        highest = max((c.id for c in self.clusters), default=-1)
        return max(highest, int(self.provenance.get("last_removed_id", -1))) + 1

    @property
    def member_count(self) -> int:
        return sum(len(c.members) for c in self.clusters)

    def member_distances(self) -> FloatArray:
        """Feature distances of every member to its exemplar."""
        return np.array([m.distance for c in self.clusters for m in c.members])

    # --- plain operations the adaptive planner builds its rules on -----------------------------

    def vote(self, cluster_id: int, delta: int = 1) -> int:
        """Add ``delta`` (negative to downvote) to a cluster's votes; returns the new count."""
        c = self.cluster(cluster_id)
        c.votes += int(delta)
        return c.votes

    def add_cluster(self, exemplar: MotionPrimitive, members: Sequence[Member] = (), candidate: bool = False) -> int:
        """A new cluster (enabled unless a candidate) around ``exemplar``; returns its id."""
        cid = self.next_id
        members = list(members) or [Member.of(exemplar, 0.0)]
        cluster = Cluster(id=cid, exemplar=exemplar, members=members, enabled=not candidate, candidate=candidate)
        self.clusters.append(cluster)
        return cid

    def add_candidate(self, observed: MotionPrimitive, parent: int | None = None) -> int:
        """A candidate cluster made of one observed MP (disabled until promoted), born from ``parent``'s commands;
        returns its id."""
        cid = self.add_cluster(observed, candidate=True)
        self.cluster(cid).parent = parent
        return cid

    def remove(self, cluster_id: int) -> None:
        """Forget a cluster; its id is never given again (plans and run records may name it)."""
        self.clusters.remove(self.cluster(cluster_id))
        self.provenance["last_removed_id"] = max(cluster_id, int(self.provenance.get("last_removed_id", -1)))

    def family(self, root: int) -> list[Cluster]:
        """The cluster ``root`` and every cluster born from its commands, in id order."""
        return [c for c in sorted(self.clusters, key=lambda c: c.id) if c.root == root]

    def add_member(self, cluster_id: int, mp: MotionPrimitive, distance: float) -> None:
        """Record that ``mp`` belongs to a cluster, at ``distance`` from its exemplar."""
        self.cluster(cluster_id).members.append(Member.of(mp, distance))

    def promote(self, cluster_id: int) -> None:
        """Make a candidate a regular, enabled cluster."""
        c = self.cluster(cluster_id)
        c.candidate = False
        c.enabled = True

    def set_enabled(self, cluster_id: int, enabled: bool) -> None:
        """Let planners use a cluster, or stop them."""
        self.cluster(cluster_id).enabled = bool(enabled)

    def record(self, action: str, **details: Any) -> None:
        """Append an entry to the provenance history."""
        self.provenance.setdefault("history", []).append({"action": action, **details})

    # --- file ----------------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "robot": self.robot.to_dict(),
            "settings": self.settings,
            "provenance": self.provenance,
            "clusters": [c.to_dict() for c in sorted(self.clusters, key=lambda c: c.id)],
        }

    @classmethod
    def from_dict(cls, doc: dict[str, Any], source: str = "") -> Library:
        where = source or "library"
        if not isinstance(doc.get("clusters"), list):
            raise InputError(f"{where}: mplog.library file has no 'clusters' list")
        if not isinstance(doc.get("robot"), dict):
            raise InputError(f"{where}: mplog.library file has no robot description")
        try:
            clusters = [Cluster.from_dict(c) for c in doc["clusters"]]
        except MplogError as exc:
            raise InputError(f"{where}: {exc}") from None
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise InputError(f"{where}: malformed cluster in the library ({type(exc).__name__}: {exc})") from None
        try:
            return cls(
                clusters=clusters,
                robot=replace(
                    Robot.from_dict(doc["robot"], source=f"{where} (robot)"),
                    assumed=str((doc.get("provenance") or {}).get("robot_assumed", "")),
                ),
                kind=str(doc.get("kind", "learned")),
                settings=dict(doc.get("settings") or {}),
                provenance=dict(doc.get("provenance") or {}),
            )
        except MplogError as exc:
            raise InputError(f"{where}: {exc}") from None

    def save(self, path: str | Path) -> Path:
        """Write the library atomically."""
        return write_document(path, "library", LIBRARY_FORMAT_VERSION, self.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> Library:
        """Read a library; a one-line InputError if it is missing, malformed, of another format or newer."""
        doc = read_document(path, "library", LIBRARY_FORMAT_VERSION)
        return cls.from_dict(doc, source=str(path))
