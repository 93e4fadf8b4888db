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
    """Commands at ``rate`` from (t0, t1, v, w) segments, and a stop at the end of the last."""
    t, v, w = [], [], []
    for t0, t1, vi, wi in segments:
        ts = np.arange(t0, t1 - 1e-9, 1.0 / rate)
        t.extend(ts)
        v.extend([vi] * ts.size)
        w.extend([wi] * ts.size)
    return Commands(np.array([*t, segments[-1][1]]), np.array([*v, 0.0]), np.array([*w, 0.0]))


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


def test_a_run_lasts_while_the_command_in_force_moves_the_robot():
    commands = _commands([(0.0, 1.0, 0.3, 0.0), (3.0, 4.6, 0.3, 0.0)])  # silence from 1.0 to 3.0 s
    # Held (the base keeps the last command): one run, to the final stop.
    assert motion_runs(commands, ExtractConfig()) == [pytest.approx((0.0, 4.6))]
    # Timed out: the stop the base made ends the first run 0.5 s after its last command.
    timed_out, added = commands.with_timeout(0.5, end=6.0)
    assert added == 1
    assert motion_runs(timed_out, ExtractConfig()) == [pytest.approx((0.0, 1.45)), pytest.approx((3.0, 4.6))]
    prims, _ = extract_primitives(_trajectory(arc(0.3), 6.0), timed_out)
    assert [p.start_time for p in prims] == pytest.approx([0.0, 3.0])


def test_a_command_stream_that_ends_moving_runs_to_the_end_of_the_trajectory():
    commands = Commands(np.array([0.0, 0.5]), np.array([0.3, 0.3]), np.zeros(2))
    assert motion_runs(commands, ExtractConfig(), end=3.2) == [pytest.approx((0.0, 3.2))]


def test_sample_commands_are_time_averages_of_the_held_command():
    commands = Commands(np.array([0.0, 0.1, 0.5, 1.0]), np.array([0.2, 0.6, 0.6, 0.6]), np.array([0.0, 1.0, 1.0, 1.0]))
    prims, _ = extract_primitives(_trajectory(arc(0.5), 2.0), commands)
    assert prims[0].commands[0] == pytest.approx([0.5 * 0.2 + 0.5 * 0.6, 0.5])
    assert prims[0].commands[1] == pytest.approx([0.6, 1.0])


def test_windows_without_poses_or_with_a_pose_gap_are_dropped_and_counted():
    traj = _trajectory(arc(0.3), 4.0)
    keep = (traj.t < 1.3) | (traj.t > 1.8)  # a 0.6 s hole in the poses
    gappy = Trajectory(traj.t[keep], traj.poses[keep])
    prims, stats = extract_primitives(gappy, _commands([(0.0, 6.0, 0.3, 0.0)]))
    assert [p.start_time for p in prims] == pytest.approx([0.0, 2.0, 3.0])
    assert stats.dropped == {"pose_gap": 1, "no_poses": 2}
    assert stats.pose_gap_limit == pytest.approx(0.5)  # five intervals of the 10 Hz poses


def test_poses_at_5_hz_with_lost_messages_are_interpolated_and_a_real_gap_drops_its_window():
    pose_at = arc(0.3, 0.4)
    rng = np.random.default_rng(4)
    t = np.arange(0.0, 8.0, 0.2) + rng.uniform(-0.03, 0.03, 40)
    t[0] = 0.0
    lost = np.isin(np.arange(40), [6, 7, 8, 20, 21])  # three and two messages lost in a row
    t = t[~lost]
    poses = Trajectory(t, np.stack([pose_at(x) for x in t]))
    commands = _commands([(0.0, 7.0, 0.3, 0.4)])
    prims, stats = extract_primitives(poses, commands)
    assert stats.dropped == {} and len(prims) == 7
    for p in prims:  # an arc interpolated linearly between poses up to 0.8 s apart
        truth = se2_relative(pose_at(p.start_time), np.stack([pose_at(p.start_time + 0.2 * k) for k in range(1, 6)]))
        assert np.abs(p.path - truth).max() < 0.02
    hole = (t < 3.0) | (t > 4.3)  # the odometry stopped for 1.3 s: a real gap
    prims, stats = extract_primitives(Trajectory(t[hole], poses.poses[hole]), commands)
    assert stats.dropped == {"pose_gap": 3} and len(prims) == 4


def test_k_and_duration_are_settings():
    prims, _ = extract_primitives(
        _trajectory(arc(0.3), 4.0), _commands([(0.0, 4.0, 0.3, 0.0)]), ExtractConfig(duration=0.5, samples=2)
    )
    assert len(prims) == 8 and all(p.samples == 2 and np.allclose(p.dt, 0.25) for p in prims)


def test_time_going_backwards_is_refused():
    with pytest.raises(InputError, match="time goes backwards"):
        Commands(np.array([0.0, 0.2, 0.1]), np.zeros(3), np.zeros(3))
