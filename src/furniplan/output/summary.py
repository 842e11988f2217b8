"""The plan in the terminal: a rich table of the steps, and the same as a dict for ``--json``."""

from __future__ import annotations

from typing import Any

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from furniplan.output.timeline import path_length_m, step_spans
from furniplan.plan import Plan, Step
from furniplan.robot.tool_specs import tool_from_dict


def summary_dict(plan: Plan) -> dict[str, Any]:
    """The summary as plain data: status, reason, duration and one row per step.

    Each row: step (1-based), part, arm (None without arms), path kind, finishing
    path length in metres, start and duration in seconds (None without arms).
    """
    rows = []
    steps = {st.index: st for st in plan.steps}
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
                **_hold_of(steps.get(span.index)),
            }
        )
    choice = plan.tool_choice
    return {
        "assembly": plan.assembly,
        "status": plan.status,
        "reason": plan.reason,
        "arms": bool(plan.steps),
        "duration_s": plan.duration_s if plan.steps else None,
        "steps": rows,
        "held_steps": sum(st.hold_arm is not None for st in plan.steps),
        "tools": {a: tool_from_dict(t).spec for a, t in sorted(plan.tools.items())},
        "tool_choice": None
        if choice is None
        else {
            "chosen": choice.chosen,
            "rejected": [{"tools": t, "status": st, "reason": r} for t, st, r in choice.rejected],
        },
        "stats": dict(plan.stats),
    }


def _hold_of(step: Step | None) -> dict[str, Any]:
    """How a step is held: the holding arm and the part it grips, or why none does."""
    if step is None:
        return {"hold_arm": None, "held_part": None, "unheld": None, "fasten": None}
    return {
        "hold_arm": step.hold_arm,
        "held_part": step.held_part,
        "unheld": step.unheld or None,
        "fasten": step.fasten or None,
    }


def print_summary(console: Console, plan: Plan) -> None:
    """Print the step table (step, part, arm, path kind, path length, time) and the totals."""
    s = summary_dict(plan)
    if plan.status != "planned":
        console.print(
            f"[bold red]No Plan Possible[/] for {escape(plan.assembly)}: {escape(plan.reason)}"
        )
        return
    table = Table("step", "part", "arm", "held by", "path", "length (mm)", "time (s)",
                  title=plan.assembly)  # fmt: skip
    for r in s["steps"]:
        time = "—" if r["duration_s"] is None else f"{r['start_s']:.1f} + {r['duration_s']:.1f}"
        length = "—" if r["path_length_m"] is None else f"{r['path_length_m'] * 1e3:.0f}"
        held = r["hold_arm"] or "—"
        if r["held_part"] is not None:
            held += f": {escape(r['held_part'])}"
        table.add_row(str(r["step"]), escape(r["part"]), r["arm"] or "—", held,
                      r["path_kind"] or "—", length, time)  # fmt: skip
    console.print(table)
    if plan.steps:
        console.print(
            f"{len(plan.steps)} steps by two arms in {plan.duration_s:.1f} s of motion; "
            f"{s['held_steps']} of {len(plan.steps) - 1} steps after the first held"
        )
        for st in plan.steps[1:]:
            if st.hold_arm is None:
                console.print(f"  step {st.index + 1} unheld: {escape(st.unheld)}")
            elif st.fasten:
                console.print(
                    f"  step {st.index + 1} relies on the parts placed being fastened: "
                    f"{escape(st.fasten)}"
                )
        if s["tool_choice"] is not None:
            _print_choice(console, s["tool_choice"])
    else:
        console.print(f"{len(s['steps'])} steps (assembly sequence only, no arm motions)")


def _print_choice(console: Console, choice: dict[str, Any]) -> None:
    """Which tools the planner picked (``--tool auto``), and why the pairs before failed."""
    console.print(f"tools picked: {escape(choice['chosen'])}")
    for r in choice["rejected"]:
        console.print(f"  not {escape(r['tools'])} ({r['status']}): {escape(r['reason'])}")
