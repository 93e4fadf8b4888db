"""The fair rules of every experiment, checked on what the runs report rather than trusted.

- One task per scenario for every arm: the same world, start, goal, faults, time limit and seed.
- One stop rule: every navigator stops when its own localization puts it within the task's ``stop_tolerance``;
  success is judged on the true end pose within ``xy_tolerance`` and no collision (``RunResult.success``).
- One localization kind for every arm (``RunResult.localization``).
- One compute-time accounting (``STATED_RULES["compute_time"]``): every navigator's simulation holds still
  while it computes (ours plans between primitives, move_base computes a control cycle between control
  periods), so a slow planner never pays in simulated time and a fast one gains nothing. Wall time is reported
  beside it.
- One ending (``STATED_RULES["ending"]``): every run, whoever drives and however it stops, ends with the same
  zero twist held ``STOP_TIME`` (``mplog.sim.rest``), so every arm is judged at rest.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from mplog.sim.rest import STOP_TIME
from mplog.sim.run_result import RunResult

STATED_RULES = {
    "compute_time": "the simulation holds still while a method computes",
    "ending": f"every run ends with a zero twist held {STOP_TIME:g} s and is judged at rest",
}
"""The rules every experiment's record and report state in words, beside the numbers its arms share."""
RULES = ("world", "start", "goal", "faults", "time_limit", "xy_tolerance", "stop_tolerance", "localization", "seed")
"""What every arm of one scenario must share, as each run reports it."""


class UnfairComparison(RuntimeError):
    """Arms of one scenario ran under different rules: a bug in the experiment, never a result."""


def rules_of(run: RunResult) -> dict[str, Any]:
    """The rules a run was held to, comparable with ``==``."""
    return {
        "world": run.world,
        "start": [float(v) for v in run.start],
        "goal": [float(v) for v in run.goal],
        "faults": run.faults.to_dict(),
        "time_limit": run.time_limit,
        "xy_tolerance": run.xy_tolerance,
        "stop_tolerance": run.stop_tolerance,
        "localization": run.localization,
        "seed": run.seed,
    }


def check_same_rules(rules: Mapping[str, Mapping[str, Any]], scenario: str = "") -> None:
    """Raise ``UnfairComparison`` naming the first rule in which two arms of one scenario differ; ``rules`` maps
    each arm to ``rules_of`` its run."""
    items = list(rules.items())
    if not items:
        return
    first_arm, first = items[0]
    for arm, mine in items[1:]:
        for rule in RULES:
            if mine[rule] != first[rule]:
                where = f"scenario {scenario}: " if scenario else ""
                raise UnfairComparison(
                    f"{where}arms {first_arm} and {arm} ran with different {rule}: {first[rule]!r} != {mine[rule]!r}"
                )
