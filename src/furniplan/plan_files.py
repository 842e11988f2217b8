"""Reading a written plan back together with the assembly it was made for."""

from __future__ import annotations

import json
from pathlib import Path

from furniplan.errors import BlueprintError
from furniplan.geometry.assembly import Assembly
from furniplan.plan import Plan
from furniplan.plan_io import read_plan


def load_plan_and_assembly(plan_path: Path, blueprint: Path | None = None) -> tuple[Plan, Assembly]:
    """The plan in ``plan_path`` and its assembly, reloaded as the plan recorded it.

    blueprint: where the assembly's files are now, when they have moved since
        planning (default: the plan's ``source``).
    """
    from furniplan.blueprint import load_assembly

    plan = read_plan(plan_path)
    record = json.loads(Path(plan_path).read_text()).get("blueprint") or {}
    source = Path(blueprint) if blueprint is not None else Path(plan.source)
    if not source.exists():
        raise BlueprintError(
            f"{plan_path}: the plan's assembly {str(source)!r} is not there any more; "
            "give its current location with --blueprint PATH"
        )
    assembly = load_assembly(
        source,
        units=record.get("units_in_file") or "auto",
        up=record.get("up_in_file") or "z",
    )
    if sorted(assembly.names) != sorted(p for p in _planned_parts(plan)):
        raise BlueprintError(
            f"{source}: its parts ({', '.join(assembly.names)}) are not the parts of the plan "
            f"{plan_path}; give the blueprint the plan was made for with --blueprint PATH"
        )
    return plan, assembly


def _planned_parts(plan: Plan) -> tuple[str, ...]:
    if plan.disassembly is not None:
        return plan.disassembly.removal_order
    return tuple(st.part for st in plan.steps)
