"""``mplog demo``'s "verify under a fault" step, as one function the demo command calls.

With a library learned on the healthy robot: plan to a goal, replay the plan open loop on the healthy robot
and under a fault (the plan misses), then navigate adaptively under the same fault (it adapts and arrives).
Everything goes into one folder; the returned lines say what was written.
"""

from __future__ import annotations

from pathlib import Path

from mplog.adapt.navigate import run_adaptive
from mplog.adapt.plot import plot_run
from mplog.adapt.verify import verify_plan, write_verification
from mplog.planning.astar import MotionPlanner
from mplog.planning.costmap import Costmap
from mplog.planning.plan import Plan
from mplog.primitives.library import Library
from mplog.sim.faults import Faults
from mplog.sim.run_result import NavigationTask
from mplog.world import World

DEMO_FAULTS = Faults(left_speed_cap=5.0)
"""The paper's left-constrained condition: both left wheels capped at 5 rad/s."""


def verify_under_fault(
    library: Library,
    world: World,
    folder: str | Path,
    goal: tuple[float, float] = (3.0, 2.0),
    faults: Faults = DEMO_FAULTS,
    plan: Plan | None = None,
) -> list[str]:
    """Verify a plan healthy and under ``faults``, then navigate adaptively under them; one line per output.

    ``plan`` (from the origin to ``goal``, e.g. the demo's plan on the extracted map) is planned on the
    world's ground truth when not given.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    lines = []
    if plan is None:
        costmap = Costmap.from_world(world, library.robot.footprint_radius)
        plan = MotionPlanner(library.enabled_exemplars(), costmap).plan((0.0, 0.0, 0.0), goal)
        plan.save(folder / "plan.json")
        lines.append(f"planned {len(plan.steps)} primitives, {plan.length:.2f} m to {goal} ({folder / 'plan.json'})")
    for name, condition in (("healthy", Faults()), ("fault", faults)):
        task = NavigationTask(world, library.robot, goal=goal, start=tuple(plan.start), faults=condition)
        checked = verify_plan(plan, task)
        plot = folder / f"verify_{name}.png"
        written = write_verification(checked, folder / f"verify_{name}.json", plot)
        lines.append(f"{checked.describe()} ({', '.join(str(w) for w in written)})")
    adapted = Library.from_dict(library.to_dict())
    task = NavigationTask(world, library.robot, goal=goal, faults=faults)
    run = run_adaptive(task, adapted, log=folder / "navigate.mcap")
    run.save(folder / "navigate.json")
    plans = run.details["plans"]
    plot_run(folder / "navigate.png", run, planned=plans[0]["poses"] if plans else None, world=world)
    adapted.save(folder / "library_adapted.json")
    a = run.details["adaptation"]
    lines.append(
        f"{run.describe()}; {a['upvotes']} upvotes, {a['downvotes']} downvotes, candidates born "
        f"{a['candidates_born'] or 'none'}, promoted {a['candidates_promoted'] or 'none'}, disabled "
        f"{a['clusters_disabled'] or 'none'} ({folder / 'navigate.json'}, navigate.png, navigate.mcap, "
        "library_adapted.json)"
    )
    return lines
