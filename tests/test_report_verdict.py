"""The verdict in plain words, and the thresholds that decide it."""

import dataclasses

import pytest

from mplog.report.degradation import Degradation, Estimate, SideResponse
from mplog.report.verdict import Thresholds, judge
from mplog.robot import Robot

ROBOT = Robot.load()


def _e(value: float, spread: float = 0.005) -> Estimate:
    return Estimate(value, spread * abs(value), (1 - spread) * value, (1 + spread) * value)


def _side(name: str, cap: float | None = None, radius: float = 0.098, uncapped_to: float = 10.5) -> SideResponse:
    return SideResponse(
        side=name,
        max_commanded=11.5,
        saturated=cap is not None,
        cap=None if cap is None else _e(cap),
        seconds_past_cap=0.0 if cap is None else 40.0,
        uncapped_to=uncapped_to,
        effective_radius=_e(radius),
    )


def _deg(
    left_cap=None, right_cap=None, ratio=1.0, track=1.31, gain=1.0, distance=80.0, turn=60.0, spread=0.005, **sides
) -> Degradation:
    return Degradation(
        left=sides.get("left") or _side("left", left_cap, 0.098 * ratio),
        right=sides.get("right") or _side("right", right_cap),
        radius_ratio=_e(ratio, spread),
        track_scale=_e(track, 2 * spread),
        speed_gain=_e(gain, spread),
        lag=_e(0.01),
        samples=600,
        moving_seconds=55.0,
        distance=distance,
        turn_angle=turn,
        residual_rms=(0.02, 0.06),
        nominal_radius=0.098,
        nominal_track=0.376,
    )


def test_healthy_says_no_degradation_and_what_it_compared_with():
    v = judge(_deg(), ROBOT)
    assert not v.degraded and not v.findings
    assert v.sentence.startswith("No degradation found (against the nominal robot description)")
    assert v.status == "healthy" and not v.unknowns
    assert "wheel radii equal within 1%" in v.sentence
    assert "left side nominal (no cap up to 10.5 rad/s" in v.sentence and "right side nominal" in v.sentence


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
    assert judge(_deg(ratio=0.97), ROBOT).degraded
    v = judge(_deg(ratio=0.97), ROBOT, thresholds=Thresholds(radius_ratio=0.04))
    assert v.status == "healthy" and "wheel radii equal within 4%" in v.sentence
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


# --- honest verdicts: a finding only when the interval clears the tolerance, else inconclusive ------------


def test_an_interval_that_straddles_the_tolerance_is_inconclusive_not_a_fault():
    """The issue's healthy 20 s log: ratio 0.977, interval 0.945 to 0.999, against a 2% tolerance."""
    log = _deg()
    log = dataclasses.replace(log, radius_ratio=Estimate(0.977, 0.014, 0.945, 0.999))
    v = judge(log, ROBOT)
    assert not v.degraded and v.status == "inconclusive"
    assert v.sentence.startswith("Inconclusive (against the nominal robot description): cannot tell whether the wheel")
    assert "straddles the ±2% tolerance" in v.sentence and "soft" not in v.sentence
    assert [(u.kind, u.side) for u in v.unknowns] == [("radius_ratio", "")]


def test_the_references_own_interval_widens_the_change():
    assert judge(_deg(ratio=0.97), ROBOT, _deg(ratio=1.0)).degraded
    wide_reference = _deg(ratio=1.0, spread=0.03)
    v = judge(_deg(ratio=0.97), ROBOT, wide_reference)
    assert not v.degraded and v.unknowns[0].kind == "radius_ratio"


def test_a_side_commanded_only_slowly_is_not_called_nominal():
    """The issue's 20 s log under a left cap of 5 rad/s, which hardly commanded past it: not 'nominal'."""
    slow_left = _side("left", uncapped_to=4.6)
    slow_left = dataclasses.replace(slow_left, max_commanded=5.2)
    v = judge(_deg(left=slow_left), ROBOT, _deg())
    assert not v.degraded and v.status == "inconclusive"
    assert "left side nominal" not in v.sentence
    assert "cannot tell whether the left side is limited" in v.sentence and "above 4.6 rad/s" in v.sentence
    assert "(needs 9.5; it peaked at 5.2)" in v.sentence, "needs 90% of what the reference ruled out (10.5)"
    assert "right side nominal" in v.sentence


def test_too_little_driving_or_turning_is_named_with_what_is_needed():
    v = judge(_deg(distance=2.0, turn=3.0), ROBOT, _deg())
    assert not v.degraded
    kinds = {u.kind for u in v.unknowns}
    assert kinds == {"radius_ratio", "speed_gain", "track_scale"}
    assert "only 2.0 m driven (needs 5 m)" in v.sentence and "only 3 rad turned (needs 6 rad)" in v.sentence
    # However clear the change, it is not a finding without the excitation.
    assert not judge(_deg(ratio=0.8, distance=2.0), ROBOT).degraded


def test_a_fit_that_does_not_describe_a_drive_judges_nothing():
    """A 20 s log under a right cap of 3.5 rad/s whose fit put the cap into the wheel sizes (ratio 4.8)."""
    broken = _deg(ratio=4.8)
    v = judge(broken, ROBOT, _deg())
    assert not v.findings and [u.kind for u in v.unknowns] == ["model"]
    assert "the drive model does not fit this log" in v.sentence


def test_a_capped_side_whose_cap_interval_reaches_the_limit_is_inconclusive():
    side = dataclasses.replace(_side("left", 18.0), cap=Estimate(18.0, 1.0, 16.0, 19.5))
    v = judge(_deg(left=side), ROBOT)
    assert not v.degraded and "cannot tell whether the left side is limited: it saturates at 18.0" in v.sentence
