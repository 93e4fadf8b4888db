import numpy as np
import pytest

from mplog.errors import ConfigError, InputError
from mplog.io.jsonfile import dumps_document
from mplog.primitives.cluster import (
    ClusterSettings,
    build_library,
    cluster_features,
    cluster_primitives,
    squared_distances,
    update_library,
)
from mplog.primitives.features import FeatureScales, feature_matrix
from mplog.primitives.kinematic import control_sampled_primitives, designed_library, integrate_twists
from mplog.primitives.primitive import MotionPrimitive
from mplog.robot import Robot
from mplog.sim.teleop_primitives import synthetic_teleop_primitives


@pytest.fixture(scope="module")
def teleop_200s() -> list[MotionPrimitive]:
    """The MPs of 200 s of generated teleoperation, the size of the paper's log."""
    return synthetic_teleop_primitives(duration=200.0, seed=0)


def _mp(v: float, w: float, samples: int = 5) -> MotionPrimitive:
    twists = np.tile([v, w], (samples, 1))
    return MotionPrimitive(commands=twists, dt=np.full(samples, 0.2), path=integrate_twists(twists, 0.2))


def test_generated_teleop_log_has_the_papers_size(teleop_200s):
    assert 140 <= len(teleop_200s) <= 200
    commands = np.stack([mp.commands for mp in teleop_200s])
    assert commands[..., 0].min() < -0.1 and commands[..., 0].max() > 0.8
    assert np.abs(commands[..., 1]).max() > 1.2
    in_place = np.abs(commands[..., 0]).max(axis=1) < 0.05
    assert in_place.sum() >= 5, "some windows are turns in place"


def test_feature_scales_weigh_units_as_documented():
    scales = FeatureScales()
    a, b = _mp(0.5, 0.0), _mp(0.6, 0.0)
    commands_only = MotionPrimitive(commands=b.commands, dt=a.dt, path=a.path)
    f = feature_matrix([a, commands_only], scales)
    assert np.linalg.norm(f[0] - f[1]) == pytest.approx(1.0), "0.1 m/s at every sample is one unit"
    shifted = MotionPrimitive(commands=a.commands, dt=a.dt, path=np.add(a.path, [0.0, 0.1, 0.0]))
    f = feature_matrix([a, shifted], scales)
    assert np.linalg.norm(f[0] - f[1]) == pytest.approx(1.0), "0.1 m sideways at every sample is one unit"
    near_pi = MotionPrimitive(commands=a.commands, dt=a.dt, path=np.tile([0.0, 0.0, np.pi - 0.01], (5, 1)))
    across = MotionPrimitive(commands=a.commands, dt=a.dt, path=np.tile([0.0, 0.0, -np.pi + 0.01], (5, 1)))
    f = feature_matrix([near_pi, across], scales)
    assert np.linalg.norm(f[0] - f[1]) == pytest.approx(0.2, rel=1e-3), "headings either side of pi are close"
    coarse = scales.with_overrides(["v=0.2"])
    assert coarse.v == 0.2 and coarse.xy == scales.xy
    with pytest.raises(ConfigError, match="NAME=VALUE"):
        scales.with_overrides(["speed=1"])
    with pytest.raises(ConfigError, match="positive"):
        scales.with_overrides(["xy=0"])
    with pytest.raises(InputError, match="different numbers of samples"):
        feature_matrix([_mp(0.5, 0.0, 5), _mp(0.5, 0.0, 4)], scales)


def test_default_preference_is_the_median_similarity(teleop_200s):
    result = cluster_primitives(teleop_200s)
    f = feature_matrix(teleop_200s, FeatureScales())
    d2 = squared_distances(f, f)[np.triu_indices(len(f), 1)]
    assert result.preference == pytest.approx(-np.median(d2))
    assert result.method == "exact" and result.converged
    # A few clusters at least, and exemplars are real MPs: every exemplar is its own cluster's member at 0.
    assert len(result.exemplars) >= 5
    assert np.all(result.labels[result.exemplars] == np.arange(len(result.exemplars)))
    assert np.all(result.distances[result.exemplars] == 0.0)


def test_every_mp_belongs_to_its_nearest_exemplar_at_the_stated_distance(teleop_200s):
    result = cluster_primitives(teleop_200s, ClusterSettings(clusters=40))
    f = feature_matrix(teleop_200s, FeatureScales())
    to_exemplars = np.sqrt(squared_distances(f, f[result.exemplars]))
    assert np.allclose(result.distances, to_exemplars[np.arange(len(f)), result.labels], atol=1e-6)
    assert np.allclose(result.distances, to_exemplars.min(axis=1), atol=1e-6)


def test_clusters_40_lands_within_20_percent_and_is_deterministic(teleop_200s):
    settings = ClusterSettings(clusters=40)
    library = build_library(teleop_200s, settings)
    assert 32 <= len(library) <= 48
    made = library.provenance["history"][-1]
    assert made["runs"] > 1 and made["clusters"] == len(library)
    assert library.member_count == len(teleop_200s)
    assert max(c.max_distance for c in library) == pytest.approx(made["max_distance"])
    again = build_library(teleop_200s, settings)
    same = dumps_document("library", 1, again.to_dict()) == dumps_document("library", 1, library.to_dict())
    assert same, "same input and settings, byte for byte the same library"
    other_seed = synthetic_teleop_primitives(duration=200.0, seed=1)
    assert 32 <= len(build_library(other_seed, settings)) <= 48


def test_two_stage_loses_little_against_exact():
    mps = synthetic_teleop_primitives(duration=800.0, seed=2)[:600]
    exact = cluster_primitives(mps, ClusterSettings(method="exact"))
    two = cluster_primitives(mps, ClusterSettings(method="two-stage", preclusters=150))
    assert two.method == "two-stage" and 140 <= two.preclusters <= 150, "k-means may leave a group empty"
    assert two.preference == pytest.approx(exact.preference), "both estimate the median from the same pairs"
    assert abs(two.distances.mean() / exact.distances.mean() - 1.0) < 0.10
    assert abs(len(two.exemplars) - len(exact.exemplars)) <= 0.2 * len(exact.exemplars)
    again = cluster_primitives(mps, ClusterSettings(method="two-stage", preclusters=150))
    assert np.array_equal(again.exemplars, two.exemplars) and np.array_equal(again.labels, two.labels)


def test_auto_method_switches_above_the_threshold(teleop_200s):
    small = ClusterSettings(two_stage_above=len(teleop_200s))
    assert cluster_primitives(teleop_200s, small).method == "exact"
    large = ClusterSettings(two_stage_above=len(teleop_200s) - 1)
    result = cluster_primitives(teleop_200s, large)
    assert result.method == "two-stage" and result.preclusters == len(teleop_200s) // 4


def test_non_convergence_is_reported(teleop_200s):
    result = cluster_primitives(teleop_200s, ClusterSettings(max_iter=20, damping=0.5))
    assert not result.converged and result.iterations == 20
    library = build_library(teleop_200s, ClusterSettings(max_iter=20, damping=0.5))
    assert library.provenance["history"][-1]["converged"] is False


def test_edge_cases():
    one = cluster_features(np.zeros((1, 30)), ClusterSettings())
    assert list(one.exemplars) == [0] and list(one.labels) == [0]
    with pytest.raises(InputError, match="no motion primitives"):
        cluster_features(np.zeros((0, 30)), ClusterSettings())
    with pytest.raises(ConfigError, match="method"):
        ClusterSettings(method="kmeans")
    with pytest.raises(ConfigError, match="preference"):
        ClusterSettings(preference=3.0)
    with pytest.raises(ConfigError, match="use --method two-stage"):
        cluster_features(np.zeros((200_000, 1)), ClusterSettings(method="exact"))


def test_update_keeps_votes_flags_and_ids(teleop_200s):
    library = build_library(teleop_200s)
    before = {c.id: (c.votes, c.enabled, c.candidate, len(c.members)) for c in library}
    library.vote(0, 3)
    library.set_enabled(1, False)
    candidate = library.add_candidate(teleop_200s[5])
    exemplars = {c.id: c.exemplar for c in library}
    radius = max(c.max_distance for c in library if not c.candidate)
    same_robot = synthetic_teleop_primitives(duration=100.0, seed=7)
    # Motions the teleop log never had: full speed ahead and fast reverse.
    novel = control_sampled_primitives(speeds=(-1.0, 2.0), turn_rates=(-0.5, 0.0, 0.5))
    report = update_library(library, same_robot + novel, sources=[{"primitives_file": "new.json"}])
    assert report.fit_distance == pytest.approx(radius)
    assert report.joined + report.in_new_clusters == len(same_robot) + len(novel)
    assert report.joined >= 0.95 * len(same_robot) and report.in_new_clusters >= len(novel)
    assert report.new_clusters >= 2, "forward and reverse novelties start clusters of their own"
    new_ids = sorted(set(c.id for c in library) - set(exemplars))
    assert new_ids == list(range(max(exemplars) + 1, max(exemplars) + 1 + report.new_clusters))
    novel_members = [m for cid in new_ids for m in library.cluster(cid).members if m.source == "kinematics"]
    assert len(novel_members) == len(novel)
    assert library.cluster(0).votes == 3 and not library.cluster(1).enabled
    assert library.cluster(candidate).candidate and len(library.cluster(candidate).members) == 1
    for cid, (votes, enabled, is_candidate, members) in before.items():
        c = library.cluster(cid)
        assert c.exemplar is exemplars[cid], "existing exemplars stay"
        assert len(c.members) >= members
        if cid not in (0, 1):
            assert (c.votes, c.enabled, c.candidate) == (votes, enabled, is_candidate)
    joined = [m for cid in before for m in library.cluster(cid).members]
    assert all(m.distance <= radius + 1e-9 for m in joined), "MPs join only within the fit distance"
    assert library.member_count == len(teleop_200s) + 1 + len(same_robot) + len(novel)
    assert library.provenance["history"][-1]["action"] == "update"
    assert library.provenance["sources"][-1] == {"primitives_file": "new.json"}


def test_update_refuses_what_it_cannot_update(teleop_200s):
    with pytest.raises(InputError, match="designed library"):
        update_library(designed_library(Robot.load("jackal")), teleop_200s)
    library = build_library(teleop_200s)
    with pytest.raises(InputError, match="different numbers of samples"):
        update_library(library, control_sampled_primitives(samples=4))
