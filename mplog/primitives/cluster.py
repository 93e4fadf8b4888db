"""Clustering motion primitives into a library with affinity propagation, at any scale.

Exact: scikit-learn's affinity propagation (Frey and Dueck 2007) on the similarity matrix
``S[i, j] = -d(i, j)**2`` of feature distances (``mplog.primitives.features``). The preference (how
readily an MP becomes an exemplar) is the median similarity unless given; ``clusters`` searches
the preference for about that many clusters. Exemplars are real MPs; every MP belongs to the
exemplar nearest to it.

Two-stage, for more MPs than the N x N matrices allow (selected above ``two_stage_above``): a
mini-batch k-means pre-clustering into ``preclusters`` groups; each group is represented by its
member nearest to the group mean, and affinity propagation runs over the representatives with
each group weighted by its size (weighted affinity propagation, Zhang et al. 2008: row i of the
similarity matrix is ``-n_i * d(mean_i, rep_j)**2``, the preference ``p - n_i * d(mean_i, rep_i)**2``),
so it chooses nearly the exemplars exact affinity propagation would choose on all the MPs. The
default preference is the median similarity of random pairs of MPs, an estimate of the exact one.
Finally every MP is assigned to its nearest exemplar.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mplog.defaults import CLUSTER_DAMPING, CLUSTER_MAX_ITER, CLUSTER_METHODS, PRECLUSTERS, TWO_STAGE_ABOVE
from mplog.errors import ConfigError, InputError, MplogError
from mplog.geometry import FloatArray
from mplog.primitives.features import FeatureScales, common_samples, feature_matrix
from mplog.primitives.library import Cluster, Library, Member
from mplog.primitives.primitive import MotionPrimitive
from mplog.progress import task
from mplog.robot import Robot

IntArray = NDArray[np.int64]

_PAIRS_FOR_MEDIAN = 200_000


@dataclass(frozen=True)
class ClusterSettings:
    """Everything that decides the clusters; stored in the library so an update clusters alike."""

    scales: FeatureScales = field(default_factory=FeatureScales)
    preference: float | None = None
    """Affinity propagation preference (a similarity, so <= 0); None for the median similarity."""
    clusters: int | None = None
    """Aim at about this many clusters by searching the preference (overrides ``preference``)."""
    method: str = "auto"
    """``exact``, ``two-stage``, or ``auto`` (two-stage above ``two_stage_above`` MPs)."""
    two_stage_above: int = TWO_STAGE_ABOVE
    preclusters: int = PRECLUSTERS
    damping: float = CLUSTER_DAMPING
    """High enough for the largest runs of ``mplog bench cluster`` to converge (its table marks a run that does not;
    lower damping failed to at its largest sizes)."""
    max_iter: int = CLUSTER_MAX_ITER
    convergence_iter: int = 75
    """Iterations with unchanged exemplars that end a run: scikit-learn's 15 at its damping of 0.5, five times as
    many at 0.9, whose messages move a fifth as far each iteration (at 15 a log of a few dozen MPs can stop at a
    false convergence, all in one cluster)."""
    seed: int = 0

    def __post_init__(self) -> None:
        if self.method not in CLUSTER_METHODS:
            raise ConfigError(f"clustering method '{self.method}': use one of {', '.join(CLUSTER_METHODS)}")
        if self.preference is not None and not (math.isfinite(self.preference) and self.preference <= 0):
            raise ConfigError(f"preference must be a similarity, a number <= 0, got {self.preference}")
        if self.clusters is not None and self.clusters < 1:
            raise ConfigError(f"--clusters must be at least 1, got {self.clusters}")
        if not 0.5 <= self.damping < 1.0:
            raise ConfigError(f"damping must be in [0.5, 1), got {self.damping}")
        if self.preclusters < 2 or self.two_stage_above < 1 or self.max_iter < 1 or self.convergence_iter < 1:
            raise ConfigError("preclusters, two_stage_above, max_iter and convergence_iter must be positive")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["scales"] = self.scales.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ClusterSettings:
        known = {f for f in cls.__dataclass_fields__ if f != "scales"}
        try:
            scales = FeatureScales.from_dict(d.get("scales", {}))
            return cls(scales=scales, **{k: v for k, v in d.items() if k in known})
        except TypeError as exc:
            raise ConfigError(f"invalid clustering settings: {exc}") from None


@dataclass(frozen=True)
class Clustering:
    """Which MPs are exemplars and which exemplar every MP belongs to."""

    exemplars: IntArray
    """(C,) indices of the exemplar MPs."""
    labels: IntArray
    """(N,) cluster of every MP, an index into ``exemplars``."""
    distances: FloatArray
    """(N,) feature distance of every MP to its exemplar."""
    method: str
    preference: float
    converged: bool
    iterations: int
    """Affinity propagation iterations of the run kept."""
    runs: int = 1
    """Affinity propagation runs (more than one when searching for a number of clusters)."""
    preclusters: int = 0
    """Groups of the pre-clustering (two-stage only)."""

    @property
    def summary(self) -> dict[str, Any]:
        """What the library's history records about this clustering."""
        return {
            "method": self.method,
            "clusters": len(self.exemplars),
            "preference": self.preference,
            "converged": self.converged,
            "iterations": self.iterations,
            "runs": self.runs,
            "preclusters": self.preclusters,
            "max_distance": float(self.distances.max()),
            "mean_distance": float(self.distances.mean()),
        }


@dataclass(frozen=True)
class _APResult:
    centers: IntArray
    labels: IntArray
    converged: bool
    iterations: int


def squared_distances(a: FloatArray, b: FloatArray) -> FloatArray:
    """(len(a), len(b)) squared Euclidean distances between rows."""
    d2 = np.einsum("ij,ij->i", a, a)[:, None] + np.einsum("ij,ij->i", b, b)[None, :] - 2.0 * (a @ b.T)
    return np.maximum(d2, 0.0, out=d2)


def nearest(features: FloatArray, centres: FloatArray, chunk: int = 8192) -> tuple[IntArray, FloatArray]:
    """Index of the nearest centre of every row and the distance to it, in chunks to bound memory."""
    labels = np.empty(len(features), dtype=np.int64)
    dist = np.empty(len(features))
    for start in range(0, len(features), chunk):
        d2 = squared_distances(features[start : start + chunk], centres)
        idx = np.argmin(d2, axis=1)
        labels[start : start + chunk] = idx
        dist[start : start + chunk] = np.sqrt(d2[np.arange(len(idx)), idx])
    return labels, dist


def _affinity_propagation(similarity: FloatArray, preference: float | FloatArray, s: ClusterSettings) -> _APResult:
    """scikit-learn's AP on a similarity matrix (consumed: it is modified in place)."""
    from sklearn.cluster import AffinityPropagation
    from sklearn.exceptions import ConvergenceWarning

    ap = AffinityPropagation(
        affinity="precomputed",
        preference=preference,
        damping=s.damping,
        max_iter=s.max_iter,
        convergence_iter=s.convergence_iter,
        copy=False,
        random_state=s.seed,
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ap.fit(similarity)
    converged = not any(issubclass(w.category, ConvergenceWarning) for w in caught)
    centers = np.asarray(ap.cluster_centers_indices_, dtype=np.int64)
    if centers.size == 0:
        raise MplogError(
            f"affinity propagation did not converge in {s.max_iter} iterations and found no exemplars; "
            "raise the damping or max_iter, or give another --preference"
        )
    return _APResult(centers, np.asarray(ap.labels_, dtype=np.int64), converged, int(ap.n_iter_))


def _search(run: Callable[[float], _APResult], start: float, target: int) -> tuple[float, _APResult, int]:
    """The preference whose AP result has the number of clusters nearest ``target``, and the runs made.

    The cluster count falls as the preference becomes more negative, so the search brackets the
    target by scaling the preference by 4, then bisects on its logarithm. It keeps the best
    converged result (ties: the first found), so the outcome depends only on the inputs.
    """
    tried: list[tuple[float, _APResult]] = []

    def count(p: float) -> int:
        result = run(p)
        tried.append((p, result))
        return len(result.centers)

    q = math.log(max(-start, 1e-12))
    lo = hi = None  # log(-p) bounds: lo gives too many clusters, hi too few
    n = count(-math.exp(q))
    for _ in range(12):
        if n == target:
            break
        if n > target:
            lo = q
            if hi is not None:
                break
            q += math.log(4.0)
        else:
            hi = q
            if lo is not None:
                break
            q -= math.log(4.0)
        n = count(-math.exp(q))
    if lo is not None and hi is not None and n != target:
        for _ in range(14):
            q = 0.5 * (lo + hi)
            n = count(-math.exp(q))
            if n == target:
                break
            if n > target:
                lo = q
            else:
                hi = q
    best = min(
        range(len(tried)),
        key=lambda i: (abs(len(tried[i][1].centers) - target), not tried[i][1].converged, i),
    )
    return tried[best][0], tried[best][1], len(tried)


def _median_similarity(features: FloatArray, seed: int) -> float:
    """The median of -d^2 over distinct pairs: exact for small sets, from random pairs for large ones."""
    n = len(features)
    if n < 2:
        return 0.0
    if n * (n - 1) // 2 <= _PAIRS_FOR_MEDIAN:
        i, j = np.triu_indices(n, 1)
    else:
        rng = np.random.default_rng(seed)
        i = rng.integers(0, n, _PAIRS_FOR_MEDIAN)
        j = (i + rng.integers(1, n, _PAIRS_FOR_MEDIAN)) % n
    return -float(np.median(np.sum((features[i] - features[j]) ** 2, axis=1)))


def _choose_method(n: int, s: ClusterSettings) -> str:
    if s.method == "auto":
        return "two-stage" if n > s.two_stage_above else "exact"
    if s.method == "exact":
        # Measured: exact AP peaks at about four N x N float64 matrices (773 MB over the baseline at 5000 MPs).
        needed = 4 * 8 * n * n
        try:
            physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        except (ValueError, OSError, AttributeError):
            physical = None
        if physical and needed > 0.8 * physical:
            raise ConfigError(
                f"exact affinity propagation on {n} MPs needs about {needed / 2**30:.0f} GB, more than this machine "
                f"has ({physical / 2**30:.0f} GB); use --method two-stage"
            )
    return s.method


def _run(similarity: FloatArray, diagonal: FloatArray, s: ClusterSettings) -> tuple[float, _APResult, int]:
    """AP with the preference of ``s``, or the preference search when ``s.clusters`` is set.

    ``diagonal`` is added to the preference of each point (zero, or the weighted self-similarity).
    A single run consumes ``similarity``; the search copies it for every run.
    """
    assert s.preference is not None
    if s.clusters is None:
        with task("affinity propagation", total=None):
            return s.preference, _affinity_propagation(similarity, s.preference + diagonal, s), 1
    with task(f"searching the preference for {s.clusters} clusters", total=None):
        return _search(lambda p: _affinity_propagation(similarity.copy(), p + diagonal, s), s.preference, s.clusters)


def cluster_features(features: FloatArray, settings: ClusterSettings) -> Clustering:
    """Cluster feature vectors (N, D); see the module docstring for the two methods."""
    n = len(features)
    if n == 0:
        raise InputError("no motion primitives to cluster")
    if not np.all(np.isfinite(features)):
        raise InputError("motion primitive features hold NaN or infinite values")
    method = _choose_method(n, settings)
    preference = settings.preference if settings.preference is not None else _median_similarity(features, settings.seed)
    s = replace(settings, preference=preference)
    if n == 1:
        return Clustering(np.zeros(1, np.int64), np.zeros(1, np.int64), np.zeros(1), method, preference, True, 0)
    if method == "exact":
        similarity = squared_distances(features, features)
        similarity *= -1.0
        preference, ap, runs = _run(similarity, np.zeros(n), s)
        del similarity
        exemplars, labels = ap.centers, ap.labels
        distances = np.sqrt(np.sum((features - features[exemplars[labels]]) ** 2, axis=1))
        preclusters = 0
    else:
        representatives, weights, means = _precluster(features, settings)
        # Weighted AP: row i is the whole group i choosing representative j as its exemplar.
        weighted = -weights[:, None] * squared_distances(means, features[representatives])
        preference, ap, runs = _run(weighted, np.diag(weighted).copy(), s)
        del weighted
        exemplars = representatives[ap.centers]
        labels, distances = nearest(features, features[exemplars])
        labels[exemplars] = np.arange(len(exemplars))
        distances[exemplars] = 0.0
        preclusters = len(representatives)
    return Clustering(
        exemplars=exemplars,
        labels=labels,
        distances=distances,
        method=method,
        preference=float(preference),
        converged=ap.converged,
        iterations=ap.iterations,
        runs=runs,
        preclusters=preclusters,
    )


def _precluster(features: FloatArray, s: ClusterSettings) -> tuple[IntArray, FloatArray, FloatArray]:
    """Mini-batch k-means groups: the representative MP of each group, the group sizes and means."""
    from sklearn.cluster import MiniBatchKMeans

    k = min(s.preclusters, max(2, len(features) // 4))
    with task(f"pre-clustering into {k} groups", total=None):
        km = MiniBatchKMeans(n_clusters=k, random_state=s.seed, batch_size=4096, n_init=1)
        groups = km.fit_predict(features)
    groups = np.unique(groups, return_inverse=True)[1]  # drop groups left empty
    order = np.argsort(groups, kind="stable")
    starts = np.flatnonzero(np.r_[True, np.diff(groups[order]) != 0])
    weights = np.diff(np.r_[starts, len(order)]).astype(float)
    means = np.add.reduceat(features[order], starts, axis=0) / weights[:, None]
    d2 = np.sum((features - means[groups]) ** 2, axis=1)
    nearest_first = np.lexsort((d2, groups))  # by group, the member nearest to the mean first
    representatives = nearest_first[starts].astype(np.int64)
    return representatives, weights, means


def cluster_primitives(primitives: Sequence[MotionPrimitive], settings: ClusterSettings | None = None) -> Clustering:
    """Cluster MPs (all with the same number of samples)."""
    settings = settings or ClusterSettings()
    return cluster_features(feature_matrix(primitives, settings.scales), settings)


def _clusters_of(primitives: Sequence[MotionPrimitive], result: Clustering, first_id: int) -> list[Cluster]:
    order = np.argsort(result.labels, kind="stable")
    bounds = np.searchsorted(result.labels[order], np.arange(len(result.exemplars) + 1))
    clusters = []
    for c, exemplar in enumerate(result.exemplars):
        members = [Member.of(primitives[i], result.distances[i]) for i in order[bounds[c] : bounds[c + 1]]]
        clusters.append(Cluster(id=first_id + c, exemplar=primitives[int(exemplar)], members=members))
    return clusters


def build_library(
    primitives: Sequence[MotionPrimitive],
    settings: ClusterSettings | None = None,
    robot: Robot | None = None,
    sources: Sequence[dict[str, Any]] = (),
) -> Library:
    """A learned library from MPs: one cluster per exemplar, its members and their spread.

    ``sources`` describes the logs (``mplog.primitives.library.source_record``); ``robot`` defaults
    to the Jackal. The clustering's method, preference and convergence go into the history.
    """
    settings = settings or ClusterSettings()
    result = cluster_primitives(primitives, settings)
    robot = robot or Robot.load("jackal")
    library = Library(
        clusters=_clusters_of(primitives, result, 0),
        robot=robot,
        kind="learned",
        settings=settings.to_dict(),
        provenance={"sources": list(sources)} | ({"robot_assumed": robot.assumed} if robot.assumed else {}),
    )
    library.record("cluster", primitives=len(primitives), **result.summary)
    return library


@dataclass(frozen=True)
class UpdateReport:
    joined: int
    """New MPs that joined an existing cluster."""
    new_clusters: int
    """Clusters started by the MPs that fitted none."""
    in_new_clusters: int
    fit_distance: float


def update_library(
    library: Library,
    primitives: Sequence[MotionPrimitive],
    sources: Sequence[dict[str, Any]] = (),
    fit_distance: float | None = None,
) -> UpdateReport:
    """Add the MPs of new logs to a learned library, in place; votes, flags and ids are kept.

    An MP joins the nearest existing (non-candidate) cluster when its feature distance to that
    exemplar is at most ``fit_distance`` (default: the largest member distance already in the
    library, so the library's "every MP within D of its exemplar" still holds). The others are
    clustered among themselves with the library's settings and the preference it was made with,
    so the new clusters are as fine as the old ones.
    """
    if library.kind != "learned":
        raise InputError(f"a {library.kind} library is not learned from logs; cluster the logs into a library instead")
    settings = ClusterSettings.from_dict(library.settings)
    pool = [c for c in library.clusters if not c.candidate]
    if not pool:
        raise InputError("library has no clusters to update")
    common_samples([c.exemplar for c in pool] + list(primitives))
    radius = fit_distance if fit_distance is not None else max(c.max_distance for c in pool)
    features = feature_matrix(primitives, settings.scales)
    idx, dist = nearest(features, feature_matrix([c.exemplar for c in pool], settings.scales))
    fits = dist <= radius
    for i in np.flatnonzero(fits):
        library.add_member(pool[int(idx[i])].id, primitives[int(i)], float(dist[i]))
    rest = [primitives[int(i)] for i in np.flatnonzero(~fits)]
    new_clusters: list[Cluster] = []
    if rest:
        made = [h for h in library.provenance.get("history", []) if h.get("action") == "cluster"]
        preference = float(made[-1]["preference"]) if made else settings.preference
        again = replace(settings, preference=preference, clusters=None)
        result = cluster_features(features[~fits], again)
        new_clusters = _clusters_of(rest, result, library.next_id)
        library.clusters.extend(new_clusters)
    library.provenance.setdefault("sources", []).extend(sources)
    report = UpdateReport(int(fits.sum()), len(new_clusters), len(rest), float(radius))
    library.record("update", primitives=len(primitives), **asdict(report))
    return report
