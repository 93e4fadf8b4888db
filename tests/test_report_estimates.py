"""Degradation estimates: exact on a plant that is the model, within the issue's tolerances on the DART robot."""

import numpy as np
import pytest
from report_logs import kinematic_log, sim_log

from mplog.errors import InputError
from mplog.odometry.trajectory import smooth
from mplog.report.degradation import DegradationConfig, estimate_degradation
from mplog.report.response import observe
from mplog.robot import Robot
from mplog.timeseries import Commands, Trajectory

ROBOT = Robot.load()
QUICK = DegradationConfig(bootstrap=20)


def test_observed_twist_of_a_circle_is_its_speed_and_turn_rate():
    t = np.arange(0.0, 20.0, 0.1)
    v, w = 0.8, 1.2
    yaw = w * t
    poses = np.stack([v / w * np.sin(yaw), v / w * (1 - np.cos(yaw)), yaw], axis=-1)
    commands = Commands(np.array([0.0]), np.array([v]), np.array([w]))
    r = observe(Trajectory(t, poses), commands, ROBOT)
    assert np.allclose(r.v_obs[r.valid], v, rtol=1e-3)
    assert np.allclose(r.w_obs[r.valid], w, rtol=1e-9)
    # A constant command through the same filter is itself.
    assert np.allclose(r.commanded_twist(ROBOT)[r.valid], [v, w], rtol=1e-9)


def test_pose_gaps_are_not_observations():
    t = np.concatenate([np.arange(0.0, 10.0, 0.1), np.arange(12.0, 20.0, 0.1)])
    poses = np.stack([0.5 * t, 0 * t, 0 * t], axis=-1)
    r = observe(Trajectory(t, poses), Commands(np.array([0.0]), np.array([0.5]), np.array([0.0])), ROBOT)
    assert not r.valid[(r.t > 9.8) & (r.t < 12.2)].any()
    assert np.allclose(r.v_obs[r.valid], 0.5)


def test_the_model_plant_is_recovered_exactly():
    trajectory, commands = kinematic_log(ROBOT, radii=(0.09, 0.1), track=0.45, caps=(5.0, np.inf))
    deg, fit = estimate_degradation(trajectory, commands, ROBOT, QUICK)
    assert fit.radii == pytest.approx((0.09, 0.1), rel=2e-3)
    assert 1.0 / fit.inverse_track == pytest.approx(0.45, rel=2e-3)
    assert deg.left.saturated and deg.left.cap.value == pytest.approx(5.0, rel=5e-3)
    assert not deg.right.saturated and deg.right.cap is None
    assert deg.radius_ratio.value == pytest.approx(0.9, rel=2e-3)
    assert deg.track_scale.value == pytest.approx(0.45 / ROBOT.track_width, rel=2e-3)


def test_a_trajectory_smoothed_by_extract_is_matched_by_smoothing_the_commands():
    trajectory, commands = kinematic_log(ROBOT, radii=(0.09, 0.1), track=0.45, caps=(5.0, np.inf))
    smoothed = smooth(trajectory, 1.1)
    declared, _ = estimate_degradation(smoothed, commands, ROBOT, QUICK, presmoothed=1.1)
    undeclared, _ = estimate_degradation(smoothed, commands, ROBOT, QUICK)
    assert declared.left.cap.value == pytest.approx(5.0, rel=5e-3)
    assert declared.radius_ratio.value == pytest.approx(0.9, rel=5e-3)
    assert declared.residual_rms[1] < 0.6 * undeclared.residual_rms[1]


def test_the_lag_between_command_and_motion_is_found():
    trajectory, commands = kinematic_log(ROBOT, radii=(0.098, 0.098), track=0.5, caps=(6.0, 4.0), lag=0.12)
    deg, fit = estimate_degradation(trajectory, commands, ROBOT, QUICK)
    assert deg.lag.value == pytest.approx(0.12, abs=0.011)
    assert deg.lag.low <= 0.12 <= deg.lag.high
    assert fit.caps == pytest.approx((6.0, 4.0), rel=5e-3)


def test_uncertainty_covers_the_truth_under_pose_noise_and_is_seeded():
    trajectory, commands = kinematic_log(ROBOT, radii=(0.098, 0.098), track=0.5, noise=True, seed=3)
    a, _ = estimate_degradation(trajectory, commands, ROBOT, QUICK, seed=1)
    b, _ = estimate_degradation(trajectory, commands, ROBOT, QUICK, seed=1)
    c, _ = estimate_degradation(trajectory, commands, ROBOT, QUICK, seed=2)
    assert a == b
    assert a.radius_ratio.std != c.radius_ratio.std
    assert 0 < a.radius_ratio.std < 0.01
    assert a.radius_ratio.low - 3 * a.radius_ratio.std < 1.0 < a.radius_ratio.high + 3 * a.radius_ratio.std


@pytest.mark.parametrize(
    ("name", "left_cap", "right_cap", "ratio"),
    [
        ("left_cap5", 5.0, None, 1.0),
        ("right_cap5", None, 5.0, 1.0),
        ("both_cap5", 5.0, 5.0, 1.0),
        ("left_radius09", None, None, 0.9),
    ],
)
def test_dart_faults_are_estimated_within_the_issue_tolerances(name, left_cap, right_cap, ratio):
    log = sim_log(name)
    deg, _ = estimate_degradation(log.trajectory, log.commands, ROBOT, QUICK)
    for side, cap in (("left", left_cap), ("right", right_cap)):
        est = deg.side(side)
        if cap is None:
            assert not est.saturated, f"{side} saturates at {est.cap}"
        else:
            assert est.saturated and est.cap.value == pytest.approx(cap, rel=0.10)
    assert deg.radius_ratio.value == pytest.approx(ratio, rel=0.02)


def test_a_payload_makes_the_robot_turn_less():
    healthy, _ = estimate_degradation(sim_log("healthy").trajectory, sim_log("healthy").commands, ROBOT, QUICK)
    loaded, _ = estimate_degradation(sim_log("payload10").trajectory, sim_log("payload10").commands, ROBOT, QUICK)
    # Measured 1.481: isotropic tyres scrub the turn to about 0.67 of the unicycle's (the shipped calibration
    # says 1.451, the real Jackal's controller uses 1.5); DART's world-aligned friction gave about 1 / 0.76.
    assert 1.35 < healthy.track_scale.value < 1.6, "a skid steer's scrub: about 1 / 0.67"
    # With friction proportional to the load a payload over the centre scales every tyre force alike, so it
    # turns the robot less only where the motors' torque limit binds: measured 1.508 against 1.481 (+1.8%,
    # each +-0.004; DART's friction pyramid had made it +10% or more). Their ranges must not overlap.
    assert loaded.track_scale.low > healthy.track_scale.high
    assert not (loaded.left.saturated or loaded.right.saturated)


def test_too_little_motion_is_refused():
    t = np.arange(0.0, 30.0, 0.1)
    standing = Trajectory(t, np.zeros((len(t), 3)))
    with pytest.raises(InputError, match="commanded motion"):
        estimate_degradation(standing, Commands(t, 0 * t, 0 * t), ROBOT)
    with pytest.raises(InputError, match="no velocity commands"):
        estimate_degradation(standing, Commands(np.zeros(0), np.zeros(0), np.zeros(0)), ROBOT)
