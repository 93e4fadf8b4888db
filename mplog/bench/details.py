"""Every recorded benchmark's own figures, for the benchmarks page: the tables its command prints, rendered again
from its ``--output`` document, so the manual's pages can point at measured numbers instead of typing them."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from mplog.text import markdown_table

Doc = dict[str, Any]


def _goal(goal: list[float]) -> str:
    return f"({goal[0]:g}, {goal[1]:g})"


def _result(run: Doc) -> str:
    return "reached" if run["success"] else "**missed**"


def sim(doc: Doc) -> list[str]:
    rows = [
        [f"{r['time_step'] * 1e3:g}", f"{r['cpu_real_time_factor']:.1f}", f"{r['real_time_factor']:.1f}",
         f"{100 * r['max_position_diff']:.2f}", f"{100 * r['final_position_diff']:.2f}", f"{r['max_yaw_diff']:.4f}"]
        for r in doc["runs"]
    ]  # fmt: skip
    header = ("time step (ms)", "x real time (CPU)", "x real time (wall)", "max drift (cm)", "end drift (cm)",
              "max yaw drift (rad)")  # fmt: skip
    return [f"{doc['duration']:g} s of varied commands; drift against the {doc['reference_step'] * 1e3:g} ms step.",
            "", *markdown_table(header, rows)]  # fmt: skip


def friction(doc: Doc) -> list[str]:
    kg = f"{doc['payload_kg']:g} kg"
    rows = [
        [f"{r['friction']:.2f}", f"{r['yaw_ratio']:.3f}", f"{r['yaw_ratio_payload']:.3f}", f"{r['acceleration']:.2f}",
         f"{r['acceleration_payload']:.2f}"]
        for r in doc["frictions"]
    ]  # fmt: skip
    header = ("friction", "in-place yaw ratio", f"+{kg}", "start acceleration (m/s2)", f"+{kg}")
    mean = sum(doc["yaw_ratios"]) / len(doc["yaw_ratios"])
    headings = [
        [f"{h:g}", f"{r:.4f}", f"{100 * (r / mean - 1):+.2f}%"]
        for h, r in zip(doc["headings"], doc["yaw_ratios"], strict=True)
    ]
    return [
        *markdown_table(header, rows),
        "",
        *markdown_table(("heading (deg)", "in-place yaw ratio", "vs mean"), headings),
    ]


def synth(doc: Doc) -> list[str]:
    s = doc["summary"]
    rows = [
        [name, f"{seconds:.2f}", f"{100 * seconds / s['wall_time']:.0f}%"] for name, seconds in doc["split"].items()
    ]
    size = f"{s['size_bytes'] / 1e6:.0f} MB ({s['format']})"
    intro = f"{s['duration']:g} s synthesized in {s['wall_time']:.1f} s; bag {size}."
    return [intro, "", *markdown_table(("part", "seconds", "share"), rows)]


def extract(doc: Doc) -> list[str]:
    rows = [[name, f"{seconds:.2f}"] for name, seconds in doc["stages"].items()]
    rows.append(["bare KISS-ICP register_frame, same scans", f"{doc['bare_register']:.2f}"])
    return [f"{doc['bag']}: {doc['scans']} scans; extract {doc['extract_seconds']:.2f} s, ratio {doc['ratio']:.3f}.",
            "", *markdown_table(("stage", "seconds"), rows)]  # fmt: skip


def cluster(doc: Doc) -> list[str]:
    rows = [
        [f"{r['n']:,}", r["method"], f"{r['seconds']:.2f}", f"{r['peak_mb']:.0f}", str(r["clusters"]),
         f"{r['iterations']}" + ("" if r["converged"] else " (not converged)"), f"{r['mean_distance']:.3f}"]
        for r in doc["results"]
    ]  # fmt: skip
    header = ("MPs", "method", "seconds", "peak MB", "clusters", "AP iterations", "mean distance to exemplar")
    return markdown_table(header, rows)


def plan(doc: Doc) -> list[str]:
    from mplog.bench.plan import from_document, report_lines

    return report_lines(from_document(doc))


def navigate(doc: Doc) -> list[str]:
    rows = [
        [r["condition"], _goal(r["goal"]), _result(r), f"{r['distance_to_goal']:.3f}", f"{r['run_time']:.1f}",
         f"{r['run_time'] / r['wall']:.1f}", str(r["replans"]), f"{r['replan_max'] * 1e3:.1f}",
         f"{r['replan_median'] * 1e3:.1f}"]
        for r in doc["runs"]
    ]  # fmt: skip
    header = ("condition", "goal", "result", "distance (m)", "simulated s", "x real time", "plans",
              "slowest replan (ms)", "median replan (ms)")  # fmt: skip
    return [f"Library: {doc['library']}; {'adapting' if doc['adapt'] else 'no adaptation'}.", "",
            *markdown_table(header, rows)]  # fmt: skip


def _baseline(doc: Doc, cycles: Callable[[Doc], list[str]], columns: tuple[str, ...]) -> list[str]:
    rows = [
        [r["condition"], _goal(r["goal"]), _result(r), f"{r['distance_to_goal']:.3f}", f"{r['run_time']:.1f}",
         f"{r['run_time'] / r['wall']:.2f}", *cycles(r["cycle_time"]), r["end_reason"]]
        for r in doc["runs"]
    ]  # fmt: skip
    header = ("condition", "goal", "result", "distance (m)", "simulated s", "x real time", *columns, "ended by")
    return [f"Localization: {doc['localization']}; control period {doc['period'] * 1e3:g} ms.", "",
            *markdown_table(header, rows)]  # fmt: skip


def dwa(doc: Doc) -> list[str]:
    return _baseline(
        doc, lambda c: [f"{c['mean'] * 1e3:.2f}", f"{c['max'] * 1e3:.1f}"], ("cycle mean (ms)", "cycle max (ms)")
    )


def mppi(doc: Doc) -> list[str]:
    lines = _baseline(
        doc,
        lambda c: [f"{c['cpu_median'] * 1e3:.1f}", f"{c['p99'] * 1e3:.1f}"],
        ("cycle CPU median (ms)", "cycle wall p99 (ms)"),
    )
    pooled = doc["pooled_cycles"]
    rows = [
        [clock, str(p["cycles"]), f"{p['median'] * 1e3:.1f}", f"{p['p99'] * 1e3:.1f}"] for clock, p in pooled.items()
    ]
    header = ("clock", "cycles", "median (ms)", "p99 (ms)")
    intro = f"Every control cycle pooled (batch {doc['batch_size']} x {doc['time_steps']}):"
    return [*lines, "", intro, "", *markdown_table(header, rows)]


def consistency(doc: Doc) -> list[str]:
    rows = [[r["steps"], f"{r['percentile']:g}", f"{r['xy']:.3f}", f"{r['yaw']:.3f}"] for r in doc["percentiles"]]
    thresholds = doc["thresholds"]
    intro = (
        f"{doc['plans']} plans, {doc['steps']} steps in {', '.join(doc['worlds'])}; thresholds at the "
        f"{doc['threshold_percentile']:g}th percentile: {thresholds['xy']:.2f} m, {thresholds['yaw']:.2f} rad "
        f"({doc['failing']:.1%} of these healthy steps fail them)."
    )
    return [intro, "", *markdown_table(("steps", "percentile", "xy (m)", "yaw (rad)"), rows)]


def adapt(doc: Doc) -> list[str]:
    rows = [
        [r["family"], f"`{r['arm']}`", f"{r['successes']}/{r['runs']}",
         f"{r['interval'][0]:.2f}-{r['interval'][1]:.2f}", str(r["wins"]), str(r["losses"]), f"{r['p_value']:.3f}",
         str(r["collisions"])]
        for r in doc["summary"]
    ]  # fmt: skip
    header = ("family", "arm", "success", "Wilson 95%", "wins vs no-adapt", "losses", "McNemar p", "collisions")
    return [f"{doc['n']} doorway scenarios per family, seed {doc['seed']}.", "", *markdown_table(header, rows)]


def fleet(doc: Doc) -> list[str]:
    rows = [[t["how"], f"{t['wall']:.1f}", f"{t['task_cpu']:.1f}", str(t["failed"])] for t in doc["timings"]]
    return [f"{doc['logs']} logs, load {doc['load']:.1f}.", "",
            *markdown_table(("how", "wall s", "task CPU s", "failed"), rows)]  # fmt: skip


def fuzz(doc: Doc) -> list[str]:
    outcomes = doc["outcomes"]
    rows = [[key, *(str(row.get(o, 0)) for o in outcomes)] for key, row in sorted(doc["counts"].items())]
    return markdown_table(("storage and command", *outcomes), rows)


def planar(doc: Doc) -> list[str]:
    rows = [
        [r["lidar"], str(r["scans"]), f"{100 * r['ate_rmse']:.1f}", f"{r['yaw_rmse_deg']:.2f}", str(r["primitives"]),
         f"{100 * r['mp_error_median']:.1f}", f"{100 * r['mp_error_p95']:.1f}", f"{r['register_ms']:.1f}"]
        for r in doc["results"]
    ]  # fmt: skip
    header = ("lidar", "scans", "ATE (cm)", "yaw RMSE (deg)", "primitives", "path error median (cm)",
              "p95 (cm)", "ms a scan")  # fmt: skip
    intro = f"One {doc['duration']:g} s drive in `{doc['world']}`, azimuth step {doc['azimuth_step']:g} degrees."
    return [intro, "", *markdown_table(header, rows)]


def real(doc: Doc) -> list[str]:
    def cell(value: float | None, spec: str) -> str:
        return "-" if value is None else format(value, spec)

    rows = [
        [rec["recording"], r["run"], r.get("refused", "") and "refused",
         cell(r.get("path_ratio"), ".3f"), cell(r.get("turning_ratio"), ".3f"), cell(r.get("ate_cm"), ".1f"),
         f"{r['scans_used']}/{r['scans_in_log']}" if "scans_used" in r else "-",
         cell(r.get("primitives_per_10s"), ".2f"), cell(r.get("wall_seconds"), ".2f")]
        for rec in doc["recordings"]
        for r in rec.get("runs", [])
    ]  # fmt: skip
    header = ("recording", "run", "", "path / odometry", "turning / odometry", "ATE (cm)", "scans used",
              "primitives per 10 s", "wall (s)")  # fmt: skip
    left_out = [f"{rec['recording']}: left out ({rec['left_out']})" for rec in doc["recordings"] if "left_out" in rec]
    return [*markdown_table(header, rows), *(["", *left_out] if left_out else [])]


def report(doc: Doc) -> list[str]:
    rows = [
        [c["name"], c["verdict"]["sentence"], "pass" if not c["problems"] else "; ".join(c["problems"])]
        for c in doc["cases"]
    ]
    intro = f"{doc['duration']:g} s logs at {doc['azimuth_step']:g} degrees azimuth, seed {doc['seed']}."
    return [intro, "", *markdown_table(("case", "verdict", "result"), rows)]


def verdict(doc: Doc) -> list[str]:
    return list(doc["table"])


DETAILS: dict[str, Callable[[Doc], list[str]]] = {
    "sim": sim,
    "friction": friction,
    "synth": synth,
    "extract": extract,
    "cluster": cluster,
    "plan": plan,
    "navigate": navigate,
    "consistency": consistency,
    "adapt": adapt,
    "dwa": dwa,
    "mppi": mppi,
    "fleet": fleet,
    "fuzz": fuzz,
    "planar": planar,
    "real": real,
    "report": report,
    "verdict": verdict,
}
"""Bench name -> its document's figures as Markdown."""
