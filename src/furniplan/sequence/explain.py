"""Text for people: a ``NoPlanPossible`` and a ``DisassemblyPlan`` as the CLI prints them."""

from __future__ import annotations

from furniplan.errors import NoPlanPossible
from furniplan.sequence.plan import DisassemblyPlan


def format_no_plan(err: NoPlanPossible, width: int = 100) -> str:
    """The reason on one line, then one indented entry per part (long entries wrapped at ';')."""
    lines = [f"No Plan Possible: {err.reason}"]
    for d in err.details:
        head, _, rest = d.partition(": ")
        if not rest:
            lines.append(f"  - {d}")
            continue
        first, *more = [s.strip() for s in rest.split("; ")]
        entry = f"  - {head}: {first}"
        for piece in more:
            if len(entry) + len(piece) + 2 > width:
                lines.append(entry + ";")
                entry = "      " + piece
            else:
                entry += "; " + piece
        lines.append(entry)
    return "\n".join(lines)


def format_plan(plan: DisassemblyPlan) -> str:
    """The removal order with each part's path kind, and the search statistics."""
    s = plan.stats
    out = [
        f"Disassembly ({plan.strategy} strategy, {plan.contact_rule} contact rule): "
        f"{len(plan.removal_order)} parts, {s.nodes_expanded} nodes, "
        f"{s.collision_checks} collision checks, {s.rrt_calls} RRT calls"
    ]
    for i, p in enumerate(plan.paths, 1):
        d = ", ".join(f"{v:+.2f}" for v in p.direction)
        out.append(f"  {i}. {p.part}: {p.kind} ({d}), {len(p.poses)} poses")
    out.append("Assembly order: " + " -> ".join(plan.assembly_order))
    return "\n".join(out)
