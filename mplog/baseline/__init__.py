"""Normal navigation, the baseline the paper compares with: move_base with a grid global planner and the
DWA local planner on nominal kinematics, calibrated once on the healthy robot, on wheel odometry."""

from mplog.baseline.navigator import run_dwa

__all__ = ["run_dwa"]
