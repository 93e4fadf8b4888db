"""The hard benchmark's report: statistics per arm, family and world, paired tests, figures and Markdown.

The figures and the Markdown are written from the ``mplog.hard`` document alone (``write_report``), so a stored run
renders again (``mplog experiment report``) without running anything.

Time to goal and path length are of the successful runs only (a failed run's time is its limit or its abort,
which says nothing about how fast the arm drives); collisions, contact time and closest approach are of
every run.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import combinations
from pathlib import Path
from typing import Any

import numpy as np

from mplog.experiments.figures import _pyplot, _save, arm_colour
from mplog.experiments.report_parts import arm_lines, heading, outcome_mark
from mplog.experiments.scenarios import ONSET_RAMP
from mplog.experiments.stats import mcnemar, success_rate
from mplog.io.atomic import write_text
from mplog.text import markdown_table


def _quantiles(values: Sequence[float]) -> dict[str, float]:
    v = np.asarray(values, dtype=float)
    if not v.size:
        return {"n": 0}
    return {
        "n": int(v.size),
        "median": float(np.median(v)),
        "p10": float(np.percentile(v, 10)),
        "p90": float(np.percentile(v, 90)),
        "max": float(v.max()),
    }


def _cell(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    won = [r for r in rows if r["success"]]
    return {
        "success": success_rate([bool(r["success"]) for r in rows]).to_dict(),
        "reached": int(sum(r["reached"] for r in rows)),
        "collided": int(sum(r["collision_samples"] > 0 for r in rows)),
        "contact_time": float(sum(r["contact_time"] for r in rows)),
        "closest_approach": _quantiles([r["closest_approach"] for r in rows]),
        "time_to_goal": _quantiles([r["run_time"] for r in won]),
        "path_length": _quantiles([r["path_length"] for r in won]),
        "distance_to_goal": _quantiles([r["distance_to_goal"] for r in rows]),
    }


def statistics(
    rows: Sequence[dict[str, Any]], arms: Sequence[str], families: Sequence[str], worlds: Sequence[str]
) -> dict[str, Any]:
    """Per family (and all) and per world: each arm's cell; per family and pair of arms: McNemar's exact test."""
    by_family: dict[str, Any] = {}
    paired: dict[str, Any] = {}
    for family in (*families, "all"):
        mine = [r for r in rows if family in (r["family"], "all")]
        by_family[family] = {arm: _cell([r for r in mine if r["arm"] == arm]) for arm in arms}
        outcome = {arm: {r["scenario"]: bool(r["success"]) for r in mine if r["arm"] == arm} for arm in arms}
        paired[family] = {}
        for a, b in combinations(arms, 2):
            common = sorted(set(outcome[a]) & set(outcome[b]))
            test = mcnemar([outcome[a][i] for i in common], [outcome[b][i] for i in common])
            paired[family][f"{a} vs {b}"] = test.to_dict()
    by_world = {
        w: {arm: _cell([r for r in rows if r["world"] == w and r["arm"] == arm]) for arm in arms} for w in worlds
    }
    return {"by_family": by_family, "by_world": by_world, "paired": paired}


def _rate(cell: dict[str, Any]) -> str:
    s = cell["success"]
    if not s["runs"]:
        return "-"
    return f"{s['successes']}/{s['runs']} ({100 * s['rate']:.0f}%; {100 * s['low']:.0f}-{100 * s['high']:.0f})"


def _q(q: dict[str, Any], digits: int = 1) -> str:
    return f"{q['median']:.{digits}f} ({q['p10']:.{digits}f}-{q['p90']:.{digits}f})" if q["n"] else "-"


ARM_COLUMNS = (
    "arm",
    "success (95% Wilson)",
    "reached, any contact",
    "collided",
    "contact (s)",
    "closest approach (m)",
    "time to goal (s)",
    "path length (m)",
)


def arm_table(cells: dict[str, dict[str, Any]]) -> list[str]:
    rows = [
        [
            f"`{arm}`",
            _rate(c),
            str(c["reached"]),
            str(c["collided"]),
            f"{c['contact_time']:.1f}",
            _q(c["closest_approach"], 2),
            _q(c["time_to_goal"]),
            _q(c["path_length"]),
        ]
        for arm, c in cells.items()
    ]
    return markdown_table(ARM_COLUMNS, rows)


def paired_table(tests: dict[str, dict[str, Any]]) -> list[str]:
    rows = []
    for pair, t in tests.items():
        a, b = pair.split(" vs ")
        counts = (str(t[k]) for k in ("only_first", "only_second", "both", "neither"))
        rows.append([f"`{a}` vs `{b}`", *counts, f"{t['p_value']:.3g}"])
    return markdown_table(("pair (A vs B)", "only A", "only B", "both", "neither", "exact McNemar p"), rows)


def write_report(folder: Path, doc: dict[str, Any]) -> list[Path]:
    """``hard.md`` and ``figures/`` from a ``mplog.hard`` document."""
    return [write_text(folder / "hard.md", markdown(doc)), *write_figures(folder, doc)]


def write_figures(folder: Path, doc: dict[str, Any]) -> list[Path]:
    """``figures/``: one figure per fault family, then the ablation's, from the document's runs and statistics."""
    arms, families = list(doc["arms"]), doc["families"]
    figures = folder / "figures"
    written = [
        family_figure(figures / f"{slug}.png", f, doc["runs"], arms, doc["worlds"]) for slug, f in families.items()
    ]
    written.append(ablation_figure(figures / "ablation.png", doc["stats"], arms, list(families.values())))
    return written


def markdown(body: dict[str, Any]) -> str:
    """``hard.md`` from a ``mplog.hard`` document."""
    stats = body["stats"]
    facts = f"{body['n']} scenarios x {len(body['arms'])} arms, {body['wall_time']:.0f} s wall time for this invocation"
    lines = [
        *heading("The hard benchmark: every arm on the same scenarios, under the same rules", body, facts),
        "",
        _rules_sentence(body["rules"]),
        "",
        "Arms:",
        "",
        *(f"- {line}" for line in arm_lines(body["arms"])),
        "",
        _scenarios_sentence(body),
        "",
        "Cells: success k/n (rate; Wilson 95% interval); time to goal and path length of the successful runs, "
        "median (10th-90th percentile); closest approach of the chassis to an obstacle cell over every run.",
        "",
        "## All families",
        "",
        *arm_table(stats["by_family"]["all"]),
        "",
        *paired_table(stats["paired"]["all"]),
        "",
        "![success per family and arm](figures/ablation.png)",
        "",
        "## Per world",
        "",
        *_per_world(stats),
        "## Per fault family",
        "",
        *_per_family(stats, body["families"]),
        "## Every scenario",
        "",
        *_scenario_table(body),
        "",
        "Files: `hard.json` (`mplog.hard`: settings, rules, every scenario and run, the statistics), `runs/` (one "
        "file per finished run, what a resumed run reuses), `figures/`.",
        "",
    ]
    return "\n".join(lines)


LOCALIZATION = {
    "ground-truth": "the simulator's pose",
    "onboard": "KISS-ICP on the simulated VLP-16",
    "wheel-odometry": "wheel odometry (the encoders)",
}


def _rules_sentence(rules: dict[str, Any]) -> str:
    loc = LOCALIZATION[rules["localization"]]
    return (
        "Rules, the same for every arm (checked on every run's own record): the same world, start, goal, faults, "
        f"time limit and seed; localization {loc}; each arm stops when its own localization puts it within "
        f"{rules['stop_tolerance']:g} m of the goal; {rules['compute_time']}; {rules['ending']}. "
        f"Success: the true end pose within {rules['xy_tolerance']:g} m of the goal and no contact with an "
        "obstacle on the way."
    )


def _scenarios_sentence(body: dict[str, Any]) -> str:
    """How the scenarios, their time limits and faults were drawn."""
    draws = body["draws"]
    r = draws["ranges"]
    text = (
        f"Scenarios: worlds {', '.join(f'`{w}`' for w in body['worlds'])} and fault families in turn; start and goal "
        f"{draws['clearance']:g} m clear of obstacles and {draws['route'][0]:g} to {draws['route'][1]:g} m apart along "
        "an 8-connected grid path that keeps the robot's disk clear (no method takes part in the draw); time limit "
        f"{draws['time_limit']['base']:g} s + {draws['time_limit']['per_metre']:g} s per metre of that path, divided "
        "by the share of a healthy robot's progress the faults leave (a capped side's top rim speed over 0.5 m/s, "
        "the torque scale, the friction over the healthy 0.8; at least 0.25). Faults: one side capped at "
        f"{r['cap'][0]:g} to {r['cap'][1]:g} rad/s; both capped; soft tyres on one side at {r['tyre'][0]:g} to "
        f"{r['tyre'][1]:g}; a {r['payload'][0]:g} to {r['payload'][1]:g} kg payload; a flat battery at "
        f"{r['torque'][0]:g} to {r['torque'][1]:g} of the torque; friction {r['friction'][0]:g} to "
        f"{r['friction'][1]:g}; compound (a capped side, a soft side and a payload); one side capped mid-run (at "
        f"{r['cap'][0]:g} to {r['cap'][1]:g} rad/s from {r['onset'][0]:g} to {r['onset'][1]:g} s into the run, "
        f"coming in over {ONSET_RAMP:g} s; counted in the time limit as if there from the start)."
    )
    if "ours-kept" in body["arms"]:
        routes = draws["warmups"]["count"]
        text += f" `ours-kept` drives {routes} other routes of the same robot first and keeps its library."
    return text


def _per_world(stats: dict[str, Any]) -> list[str]:
    lines = []
    for world, cells in stats["by_world"].items():
        lines += [f"### `{world}`", "", *arm_table(cells), ""]
    return lines


def _per_family(stats: dict[str, Any], slugs: dict[str, str]) -> list[str]:
    """Every fault family's arms, pairs and figure (``slugs``: figure name -> family)."""
    lines = []
    for family, cells in stats["by_family"].items():
        if family == "all":
            continue
        slug = next(k for k, v in slugs.items() if v == family)
        lines += [
            f"### {family}",
            "",
            *arm_table(cells),
            "",
            *paired_table(stats["paired"][family]),
            "",
            f"![{family}](figures/{slug}.png)",
            "",
        ]
    return lines


def _scenario_table(body: dict[str, Any]) -> list[str]:
    runs = {(row["scenario"], row["arm"]): row for row in body["runs"]}
    rows = []
    for s in body["scenarios"]:
        cells = []
        for arm in body["arms"]:
            row = runs[(s["index"], arm)]
            mark = outcome_mark(row["success"], row["reached"], "contact")
            cells.append(f"{mark} {row['distance_to_goal']:.2f} m, {row['run_time']:.0f} s")
        route = f"{s['grid_path_length']:.1f}"
        rows.append([str(s["index"]), s["world"], s["fault"], route, f"{s['time_limit']:g}", *cells])
    columns = ("#", "world", "fault", "route (m)", "limit (s)", *(f"`{a}`" for a in body["arms"]))
    return markdown_table(columns, rows)


def family_figure(
    path: Path, family: str, rows: Sequence[dict[str, Any]], arms: Sequence[str], worlds: Sequence[str]
) -> Path:
    """Success rate per world and arm (Wilson 95% bars), and time to goal of the successful runs per arm."""
    plt = _pyplot()
    mine = [r for r in rows if r["family"] == family]
    fig, (ax_rate, ax_time) = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [1.4, 1.0]})
    width = 0.8 / max(len(arms), 1)
    for k, arm in enumerate(arms):
        label: str | None = arm
        for j, world in enumerate(worlds):
            rate = success_rate([bool(r["success"]) for r in mine if r["arm"] == arm and r["world"] == world])
            if not rate.runs:
                continue
            x = j + (k - 0.5 * (len(arms) - 1)) * width
            ax_rate.bar(x, 100 * rate.rate, width, color=arm_colour(arm), label=label)
            label = None
            ax_rate.errorbar(
                x, 100 * rate.rate, [[100 * (rate.rate - rate.low)], [100 * (rate.high - rate.rate)]], color="black"
            )
    ax_rate.set_xticks(range(len(worlds)), worlds)
    ax_rate.set_ylim(0, 105)
    ax_rate.set_ylabel("success (%), Wilson 95% interval")
    if mine:  # a short run may draw no scenario of this family: an empty figure, without a legend
        ax_rate.legend(fontsize=8)
    times = [[r["run_time"] for r in mine if r["arm"] == arm and r["success"]] for arm in arms]
    ax_time.boxplot([t if t else [np.nan] for t in times], tick_labels=list(arms))
    ax_time.set_ylabel("time to goal of successful runs (s)")
    ax_time.tick_params(axis="x", labelrotation=30)
    fig.suptitle(f"{family}: {len({r['scenario'] for r in mine})} scenarios")
    fig.tight_layout()
    return _save(fig, path)


def ablation_figure(path: Path, stats: dict[str, Any], arms: Sequence[str], families: Sequence[str]) -> Path:
    """Every arm's success per family (and over all), with Wilson 95% intervals: which part of ours earns what."""
    plt = _pyplot()
    groups = [*families, "all"]
    fig, ax = plt.subplots(figsize=(max(8.0, 1.6 * len(groups)), 4.8))
    width = 0.8 / max(len(arms), 1)
    for k, arm in enumerate(arms):
        for j, family in enumerate(groups):
            s = stats["by_family"][family][arm]["success"]
            if not s["runs"]:
                continue
            x = j + (k - 0.5 * (len(arms) - 1)) * width
            ax.bar(x, 100 * s["rate"], width, color=arm_colour(arm), label=arm if j == 0 else None)
            ax.errorbar(
                x, 100 * s["rate"], [[100 * (s["rate"] - s["low"])], [100 * (s["high"] - s["rate"])]], color="k"
            )
    ax.set_xticks(range(len(groups)), [g.replace(", ", ",\n") for g in groups], fontsize=9)
    ax.set_ylim(0, 105)
    ax.set_ylabel("success (%), Wilson 95% interval")
    ax.legend(fontsize=8, ncol=len(arms))
    ax.set_title("success per fault family and arm")
    fig.tight_layout()
    return _save(fig, path)
