"""The plan in the terminal: a rich table of the steps, and the same as a dict for ``--json``."""

from __future__ import annotations

from typing import Any

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from furniplan.output.timeline import path_length_m, step_spans
from furniplan.plan import Plan


def summary_dict(plan: Plan) -> dict[str, Any]:
    """The summary as plain data: status, reason, duration and one row per step.

    Each row: step (1-based), part, arm (None without arms), path kind, finishing
    path length in metres, start and duration in seconds (None without arms).
    """
    rows = []
    for span in step_spans(plan):
        kind, length = None, None
        if plan.disassembly is not None:
            path = plan.disassembly.path(span.part)
            kind, length = path.kind, path_length_m(path.poses)
        rows.append(
            {
                "step": span.index + 1,
                "part": span.part,
                "arm": span.arm or None,
                "path_kind": kind,
                "path_length_m": length,
                "start_s": span.start_s if plan.steps else None,
                "duration_s": span.end_s - span.start_s if plan.steps else None,
            }
        )
    return {
        "assembly": plan.assembly,
        "status": plan.status,
        "reason": plan.reason,
        "arms": bool(plan.steps),
        "duration_s": plan.duration_s if plan.steps else None,
        "steps": rows,
        "stats": dict(plan.stats),
    }


def print_summary(console: Console, plan: Plan) -> None:
    """Print the step table (step, part, arm, path kind, path length, time) and the totals."""
    s = summary_dict(plan)
    if plan.status != "planned":
        console.print(
            f"[bold red]No Plan Possible[/] for {escape(plan.assembly)}: {escape(plan.reason)}"
        )
        return
    table = Table("step", "part", "arm", "path", "length (mm)", "time (s)", title=plan.assembly)
    for r in s["steps"]:
        time = "—" if r["duration_s"] is None else f"{r['start_s']:.1f} + {r['duration_s']:.1f}"
        length = "—" if r["path_length_m"] is None else f"{r['path_length_m'] * 1e3:.0f}"
        table.add_row(
            str(r["step"]), escape(r["part"]), r["arm"] or "—", r["path_kind"] or "—", length, time
        )
    console.print(table)
    if plan.steps:
        console.print(f"{len(plan.steps)} steps by two arms in {plan.duration_s:.1f} s of motion")
    else:
        console.print(f"{len(s['steps'])} steps (assembly sequence only, no arm motions)")
