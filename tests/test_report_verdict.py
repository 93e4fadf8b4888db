"""The verdict in plain words, and the thresholds that decide it."""

import pytest

from mplog.report.degradation import Degradation, Estimate, SideResponse
from mplog.report.verdict import Thresholds, judge
from mplog.robot import Robot

ROBOT = Robot.load()


def _e(value: float) -> Estimate:
    return Estimate(value, 0.01 * abs(value), 0.98 * value, 1.02 * value)


def _side(name: str, cap: float | None = None, radius: float = 0.098) -> SideResponse:
    return SideResponse(
        side=name,
        max_commanded=11.5,
        saturated=cap is not None,
        cap=None if cap is None else _e(cap),
        seconds_past_cap=0.0 if cap is None else 40.0,
        effective_radius=_e(radius),
    )


def _deg(left_cap=None, right_cap=None, ratio=1.0, track=1.31, gain=1.0) -> Degradation:
    return Degradation(
        left=_side("left", left_cap, 0.098 * ratio),
        right=_side("right", right_cap),
        radius_ratio=_e(ratio),
        track_scale=_e(track),
        speed_gain=_e(gain),
        lag=_e(0.01),
        samples=600,
        moving_seconds=55.0,
        residual_rms=(0.02, 0.06),
        nominal_radius=0.098,
        nominal_track=0.376,
    )


def test_healthy_says_no_degradation_and_what_it_compared_with():
    v = judge(_deg(), ROBOT)
    assert not v.degraded and not v.findings
    assert v.sentence.startswith("No degradation found (against the nominal robot description)")
    assert "wheel radii equal within 1%" in v.sentence
    assert "left side nominal" in v.sentence and "right side nominal" in v.sentence


def test_a_capped_side_is_named_with_its_speed_first():
    v = judge(_deg(left_cap=5.0), ROBOT, _deg())
    assert v.degraded
    assert v.sentence.startswith(
        "Degraded (against the healthy reference): left side limited to about 5.0 rad/s (0.49 m/s)"
    )
    assert "right side nominal" in v.sentence
    assert [f.kind for f in v.findings] == ["speed_cap"]


def test_both_sides_capped_is_one_finding():
    v = judge(_deg(left_cap=5.0, right_cap=5.2), ROBOT)
    assert [(f.kind, f.side) for f in v.findings] == [("speed_cap", "both")]
    assert "both sides limited to about 5.1 rad/s" in v.sentence


def test_a_cap_the_reference_shares_is_not_a_fault():
    v = judge(_deg(left_cap=5.0), ROBOT, _deg(left_cap=5.2))
    assert not v.degraded
    assert "left side limited to about 5.0 rad/s, as in the reference" in v.sentence


@pytest.mark.parametrize(("ratio", "smaller"), [(0.9, "left"), (1.1, "right")])
def test_unequal_radii_name_the_smaller_side(ratio, smaller):
    v = judge(_deg(ratio=ratio), ROBOT)
    assert v.findings[0].kind == "radius_ratio" and v.findings[0].side == smaller
    assert f"the {smaller} wheels roll on a" in v.sentence and "smaller radius" in v.sentence


def test_radius_threshold_is_the_named_setting():
    assert not judge(_deg(ratio=0.985), ROBOT).degraded
    assert judge(_deg(ratio=0.985), ROBOT, thresholds=Thresholds(radius_ratio=0.01)).degraded
    # Against a reference the ratio is compared with the reference's, not with 1.
    assert not judge(_deg(ratio=0.95), ROBOT, _deg(ratio=0.95)).degraded


def test_the_track_scale_is_judged_only_against_a_reference():
    loaded = _deg(track=1.60)
    assert not judge(loaded, ROBOT).degraded, "skid-steer scrub is not a fault"
    v = judge(loaded, ROBOT, _deg(track=1.31))
    assert v.findings[0].kind == "track_scale"
    assert "turns 18% less than the reference" in v.sentence and "payload" in v.sentence


def test_a_slow_robot_is_named():
    v = judge(_deg(gain=0.9), ROBOT)
    assert v.findings[0].kind == "speed_gain"
    assert "drives 10% slower than commanded" in v.sentence
