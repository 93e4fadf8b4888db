"""The arms an experiment compares, by name: every method, and every part of ours switched on or off.

An arm drives one ``NavigationTask`` on a fresh localizer of the experiment's kind and returns its
``RunResult``. The experiment hands every arm of a scenario the same task and the same localization kind
(``mplog.experiments.fairness`` checks the runs afterwards), so arms differ only in how they navigate.
Adding a method is one entry in ``ARMS``.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from mplog.defaults import ARM_NAMES
from mplog.errors import InputError
from mplog.localization import localizer_for
from mplog.primitives.library import Library
from mplog.sim.run_result import NavigationTask, RunResult

LIDAR_AZIMUTH_STEP = 1.0
"""Degrees between the simulated VLP-16's firings when a method localizes with KISS-ICP (as the healthy log)."""


@dataclass(frozen=True)
class ArmInput:
    """What one run of an arm needs: the task, the localization kind and the libraries (as documents)."""

    task: NavigationTask
    localization: str
    """A name of ``mplog.localization.LOCALIZATIONS``; every arm of an experiment gets the same."""
    healthy: dict[str, Any]
    """The library learned from the healthy log (each run adapts a fresh copy)."""
    designed: dict[str, Any] | None = None
    """The kinematic library (``mplog library from-kinematics``), for ``ours-designed``."""
    warmups: tuple[NavigationTask, ...] = ()
    """For ``ours-kept``: earlier runs of the same robot (same world and faults) that the kept library goes through
    before the measured run."""


@dataclass(frozen=True)
class Arm:
    name: str
    label: str
    """Short name for tables and figures."""
    description: str
    drive: Callable[[ArmInput], RunResult]


def _localizer(given: ArmInput, task: NavigationTask | None = None) -> Any:
    return localizer_for(given.localization, task or given.task, LIDAR_AZIMUTH_STEP)


def _ours(settings: dict[str, Any], library: str = "healthy") -> Callable[[ArmInput], RunResult]:
    def drive(given: ArmInput) -> RunResult:
        from mplog.adapt.navigate import NavigatorSettings, run_adaptive

        doc = given.designed if library == "designed" else given.healthy
        if doc is None:
            raise InputError("ours-designed needs the kinematic library")
        return run_adaptive(given.task, Library.from_dict(doc), NavigatorSettings(**settings), _localizer(given))

    return drive


def _ours_kept(given: ArmInput) -> RunResult:
    """The warm-up runs, then the measured one, all with one library (as ``mplog navigate --save-library`` keeps
    it between runs); the warm-ups' outcomes go into the measured run's details."""
    from mplog.adapt.navigate import run_adaptive
    from mplog.errors import PlanningError

    library = Library.from_dict(given.healthy)
    warmups = []
    for task in given.warmups:
        try:
            run = run_adaptive(task, library, localizer=_localizer(given, task))
            warmups.append({"goal": list(task.goal), "success": run.success, "end_reason": run.end_reason})
        except PlanningError as exc:
            warmups.append({"goal": list(task.goal), "success": False, "end_reason": f"no first plan: {exc}"})
    run = run_adaptive(given.task, library, localizer=_localizer(given))
    return dataclasses.replace(run, details={**run.details, "warmups": warmups, "clusters_kept": len(library)})


def _dwa(given: ArmInput) -> RunResult:
    from mplog.baseline import run_dwa

    return run_dwa(given.task, localization=_localizer(given))


def _mppi(given: ArmInput) -> RunResult:
    from mplog.baseline.mppi import run_mppi

    return run_mppi(given.task, localization=_localizer(given))


ARMS: dict[str, Arm] = {
    arm.name: arm
    for arm in (
        Arm("ours", "ours", "adaptive MPs: replans after every primitive, votes and adapts the library", _ours({})),
        Arm(
            "ours-no-adapt",
            "ours, no voting",
            "the same loop without voting: replans from the observed pose",
            _ours({"adapt": False}),
        ),
        Arm(
            "ours-paper",
            "ours, the paper's execution",
            "the paper's execution: the plan primitive by primitive, replanning when one is inconsistent or the plan "
            "ends; voting on",
            _ours({"execution": "paper"}),
        ),
        Arm(
            "ours-predict",
            "ours, predicted candidates",
            "adaptive, plus candidates predicted by a drive model fitted to the primitives driven so far",
            _ours({"predict": True}),
        ),
        Arm(
            "ours-designed",
            "ours, kinematic library",
            "adaptive, from the kinematic library instead of the learned one",
            _ours({}, "designed"),
        ),
        Arm(
            "ours-kept",
            "ours, library kept",
            "adaptive, one library kept through earlier runs of the same robot",
            _ours_kept,
        ),
        Arm("dwa", "move_base (DWA)", "normal navigation: move_base with navfn and the DWA local planner", _dwa),
        Arm("mppi", "Nav2 (MPPI)", "Nav2 with NavFn and the MPPI controller on the nominal model", _mppi),
    )
}
if tuple(ARMS) != ARM_NAMES:  # the command line lists ARM_NAMES without importing this module
    raise RuntimeError(f"mplog.defaults.ARM_NAMES {ARM_NAMES} must name the arms here, {tuple(ARMS)}")


def parse_arms(text: str) -> tuple[str, ...]:
    """``--arms a,b,c`` as names, each known and runnable in this build, without repeats; a one-line error else."""
    names = tuple(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    if not names:
        raise InputError(f"--arms: give one or more of {', '.join(ARMS)}")
    for name in names:
        if name not in ARMS:
            raise InputError(f"--arms: unknown arm '{name}': use some of {', '.join(ARMS)}")
    return names


def run_arm(name: str, given: ArmInput) -> RunResult:
    """One run of arm ``name`` (a module-level function, so a process pool can call it), with the CPU seconds it
    took in ``details["cpu_time"]`` (a fairer measure than wall time on a loaded machine)."""
    cpu = time.process_time()
    run = ARMS[name].drive(given)
    return dataclasses.replace(run, details={**run.details, "cpu_time": time.process_time() - cpu})
