"""The paper's Table I as data: its four locomotion conditions, its two goals and its own numbers, which Table I's
run (``table1``) and its report (``table1_report``) both read."""

from __future__ import annotations

from mplog.sim.faults import Faults

CONDITIONS: dict[str, tuple[str, Faults]] = {
    "normal": ("Normal", Faults()),
    "right": ("Right Constrained", Faults(right_speed_cap=5.0)),
    "left": ("Left Constrained", Faults(left_speed_cap=5.0)),
    "overload": ("Overload", Faults(left_speed_cap=5.0, right_speed_cap=5.0)),
}
"""The paper's conditions in its order: name on the command line -> (the paper's label, faults)."""
GOALS: tuple[tuple[float, float], ...] = ((3.0, 2.0), (3.0, -2.0))

PaperEntry = tuple[float, tuple[float, float], float, float, int]
PAPER: dict[tuple[str, str, tuple[float, ...]], PaperEntry] = {
    ("normal", "dwa", (3.0, 2.0)): (3.35, (3.05, 2.22), 6.87, 0.22, 1),
    ("normal", "dwa", (3.0, -2.0)): (3.27, (2.52, -1.81), 6.67, 0.51, 1),
    ("normal", "ours", (3.0, 2.0)): (3.91, (3.17, 2.03), 7.62, 0.27, 1),
    ("normal", "ours", (3.0, -2.0)): (4.06, (3.25, -1.78), 7.62, 0.33, 1),
    ("right", "dwa", (3.0, 2.0)): (6.01, (5.25, -0.74), 15.06, 3.54, 0),
    ("right", "dwa", (3.0, -2.0)): (6.40, (3.70, -3.27), 15.10, 1.45, 0),
    ("right", "ours", (3.0, 2.0)): (5.20, (3.65, 1.68), 15.01, 0.73, 1),
    ("right", "ours", (3.0, -2.0)): (5.73, (3.29, -2.71), 15.01, 0.77, 1),
    ("left", "dwa", (3.0, 2.0)): (7.12, (5.10, 2.96), 17.05, 2.31, 0),
    ("left", "dwa", (3.0, -2.0)): (4.76, (4.19, 0.98), 12.04, 3.21, 0),
    ("left", "ours", (3.0, 2.0)): (6.04, (2.55, 1.74), 17.00, 0.52, 1),
    ("left", "ours", (3.0, -2.0)): (4.65, (3.15, -1.84), 12.01, 0.21, 1),
    ("overload", "dwa", (3.0, 2.0)): (3.86, (3.65, 0.42), 10.04, 1.71, 0),
    ("overload", "dwa", (3.0, -2.0)): (3.58, (3.55, -0.36), 8.06, 1.73, 0),
    ("overload", "ours", (3.0, 2.0)): (3.74, (3.11, 1.77), 10.05, 0.25, 1),
    ("overload", "ours", (3.0, -2.0)): (3.25, (2.66, -1.72), 8.00, 0.44, 1),
}
"""The paper's Table I: (condition, method, goal) -> path length (m), end point, run time (s), distance to goal
(m), result (the paper's 1/0; it marked runs ending up to 0.77 m away as successes)."""


def goal_text(goal: tuple[float, ...] | list[float]) -> str:
    """A goal as the table and the report name it: ``(3, 2)``."""
    return f"({goal[0]:g}, {goal[1]:g})"
