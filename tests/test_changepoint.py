"""The change-point estimate: a fault that starts mid-log is found with an onset interval holding its true
start; a healthy log, or one whose fault is there throughout, gives no change point."""

import numpy as np
import pytest
from report_logs import sim_log

from mplog.report.changepoint import ChangePointConfig, estimate_change_point
from mplog.report.degradation import estimate_degradation
from mplog.report.document import _truth_table
from mplog.report.truth import TruthValues
from mplog.robot import Robot
from mplog.sim.faults import Faults


def change_point(name: str, seed: int, **config):
    return estimated(name, seed, **config)[1]


def estimated(name: str, seed: int, **config):
    log = sim_log(name, seed)
    estimates, fit = estimate_degradation(log.trajectory, log.commands, Robot.load())
    return estimates, estimate_change_point(fit, float(log.commands.t[0]), ChangePointConfig(**config))


def test_a_cap_from_30_s_is_found_with_an_interval_holding_30_s():
    estimates, cp = estimated("left_cap5_at30", 2)
    assert cp.detected and cp.p_value <= 0.01
    low, high = cp.interval
    assert low <= 30.0 <= high and high - low < 5.0
    left, right = cp.sides
    assert left.after.cap == pytest.approx(5.0, abs=0.3) and (left.before.cap is None or left.before.cap > 7.0)
    assert left.effect > 0.2 > right.effect
    text = "\n".join(cp.markdown())
    assert "The behaviour changed at **" in text and "| left |" in text
    truth = TruthValues.from_truth({"faults": Faults.parse(["left_speed_cap=5@30"]).to_dict()}, 20.0)
    row = _truth_table(truth, estimates, cp)[-1]
    assert row.startswith("| fault onset (s) | 30 | ") and cp.describe_onset() in row


def test_a_smaller_right_tyre_from_20_s_is_found():
    cp = change_point("right_radius085_at20", 0)
    assert cp.detected and cp.interval[0] <= 20.0 <= cp.interval[1]
    left, right = cp.sides
    assert right.effect > 0.1 and right.effect > left.effect
    # The tyre shows in the right side's gain alone. (The tyre model's torque-limited starts make both sides
    # fit a spurious cap near 8 rad/s on either side of the split, which the left side's effect picks up.)
    assert right.after.gain < right.before.gain - 0.1
    assert abs(left.after.gain - left.before.gain) < 0.02


@pytest.mark.parametrize("name", ["healthy", "left_cap5"])
def test_no_change_point_in_a_log_without_a_change(name):
    cp = change_point(name, 0)
    assert not cp.detected and cp.interval is None
    assert cp.markdown()[0].startswith("No change of behaviour during the log")
    assert cp.to_dict()["detected"] is False


def test_a_log_too_short_to_split_has_no_test():
    assert change_point("healthy", 0, min_segment=31.0) is None


def test_the_truth_of_a_scheduled_log_has_its_onsets_and_final_values():
    faults = Faults.parse(["left_speed_cap=5@30", "payload_kg=3@2..10"])
    truth = TruthValues.from_truth({"faults": faults.to_dict()}, max_wheel_speed=20.0)
    assert truth.onsets == (2.0, 30.0) and truth.left_cap == 5.0 and truth.payload_kg == 0.0
    assert "left_speed_cap=5 rad/s from 30 s" in truth.faults
    assert np.isclose(truth.radius_ratio, 1.0)
