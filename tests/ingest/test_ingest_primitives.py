"""Algorithm 1 as made exact in mplog.primitives.extract: runs, windows, samples, drops."""

from __future__ import annotations

import numpy as np
import pytest
from bagtools import arc

from mplog.errors import InputError
from mplog.geometry import se2_relative
from mplog.primitives.extract import ExtractConfig, extract_primitives, motion_runs
from mplog.timeseries import Commands, Trajectory


def _commands(segments: list[tuple[float, float, float, float]], rate: float = 20.0) -> Commands:
    """Commands at ``rate`` from (t0, t1, v, w) segments."""
    t, v, w = [], [], []
    for t0, t1, vi, wi in segments:
        ts = np.arange(t0, t1 - 1e-9, 1.0 / rate)
        t.extend(ts)
        v.extend([vi] * ts.size)
        w.extend([wi] * ts.size)
    return Commands(np.array(t), np.array(v), np.array(w))


def _trajectory(pose_at, t1: float, rate: float = 10.0) -> Trajectory:
    t = np.arange(0.0, t1 + 1e-9, 1.0 / rate)
    return Trajectory(t, np.stack([pose_at(x) for x in t]))


def test_a_run_is_cut_into_whole_windows_of_k_samples_relative_to_the_start():
    pose_at = arc(0.4, 0.2, (1.0, 2.0, 0.5))
    prims, stats = extract_primitives(_trajectory(pose_at, 5.0), _commands([(0.0, 3.4, 0.4, 0.2)]), source="x.mcap")
    assert [p.start_time for p in prims] == pytest.approx([0.0, 1.0, 2.0])
    assert stats.runs == 1 and stats.windows == 3 and stats.remainder_seconds == pytest.approx(0.4)
    for p in prims:
        assert p.samples == 5 and np.allclose(p.dt, 0.2) and p.duration == pytest.approx(1.0)
        assert np.allclose(p.commands, [[0.4, 0.2]] * 5)
        truth = se2_relative(pose_at(p.start_time), np.stack([pose_at(p.start_time + 0.2 * k) for k in range(1, 6)]))
        assert np.abs(p.path - truth).max() < 2e-3  # linear interpolation of 10 Hz poses on an arc
        assert np.allclose(p.start_pose, pose_at(p.start_time), atol=1e-9)
        assert p.source == "x.mcap"


def test_commanded_stand_still_is_skipped_and_each_run_starts_its_own_windows():
    commands = _commands([(0.0, 1.5, 0.3, 0.0), (1.5, 3.0, 0.0, 0.0), (3.0, 5.2, 0.2, -0.5)])
    prims, stats = extract_primitives(_trajectory(arc(0.1), 6.0), commands)
    assert stats.runs == 2
    assert [p.start_time for p in prims] == pytest.approx([0.0, 3.0, 4.0])
    assert all(np.all(p.commands[:, 0] > 0) for p in prims)


def test_commands_that_stop_arriving_end_the_run():
    commands = _commands([(0.0, 1.0, 0.3, 0.0), (3.0, 4.6, 0.3, 0.0)])  # silence from 1.0 to 3.0 s
    runs = motion_runs(commands, ExtractConfig(max_command_gap=0.5))
    # Each run lasts one command period (0.05 s) after its last command.
    assert runs == [pytest.approx((0.0, 1.0)), pytest.approx((3.0, 4.6))]
    prims, _ = extract_primitives(_trajectory(arc(0.3), 6.0), commands)
    assert [p.start_time for p in prims] == pytest.approx([0.0, 3.0])


def test_sample_commands_are_time_averages_of_the_held_command():
    commands = Commands(np.array([0.0, 0.1, 0.5, 1.0]), np.array([0.2, 0.6, 0.6, 0.6]), np.array([0.0, 1.0, 1.0, 1.0]))
    prims, _ = extract_primitives(_trajectory(arc(0.5), 2.0), commands, ExtractConfig(max_command_gap=1.0))
    assert prims[0].commands[0] == pytest.approx([0.5 * 0.2 + 0.5 * 0.6, 0.5])
    assert prims[0].commands[1] == pytest.approx([0.6, 1.0])


def test_windows_without_poses_or_with_a_pose_gap_are_dropped_and_counted():
    traj = _trajectory(arc(0.3), 4.0)
    keep = (traj.t < 1.3) | (traj.t > 1.8)  # a 0.6 s hole in the poses
    gappy = Trajectory(traj.t[keep], traj.poses[keep])
    prims, stats = extract_primitives(gappy, _commands([(0.0, 6.0, 0.3, 0.0)]))
    assert [p.start_time for p in prims] == pytest.approx([0.0, 2.0, 3.0])
    assert stats.dropped == {"pose_gap": 1, "no_poses": 2}


def test_k_and_duration_are_settings():
    prims, _ = extract_primitives(
        _trajectory(arc(0.3), 4.0), _commands([(0.0, 4.0, 0.3, 0.0)]), ExtractConfig(duration=0.5, samples=2)
    )
    assert len(prims) == 8 and all(p.samples == 2 and np.allclose(p.dt, 0.25) for p in prims)


def test_time_going_backwards_is_refused():
    with pytest.raises(InputError, match="time goes backwards"):
        Commands(np.array([0.0, 0.2, 0.1]), np.zeros(3), np.zeros(3))
