"""``check_plan_file``: the independent check of a plan as written, for
``furniplan check``."""

from __future__ import annotations

from pathlib import Path

from furniplan.check.sequence import check_disassembly
from furniplan.check.two_arm import CheckResult, check_two_arm_plan
from furniplan.io.plan_files import load_plan_and_assembly


def check_plan_file(plan_path: str | Path, blueprint: str | Path | None = None) -> CheckResult:
    """Every way the plan in ``plan_path`` fails the independent check (none: valid).

    The assembly is reloaded as the plan recorded it (``blueprint``: where its
    files are now, if moved since planning). A plan without arm steps
    (``--no-arms``) has its sequence checked; a plan with no plan in it (status
    not "planned") is reported as such. A file that cannot be read raises
    ``BlueprintError`` naming the file and what to do.
    """
    plan, assembly = load_plan_and_assembly(
        Path(plan_path), None if blueprint is None else Path(blueprint)
    )
    if plan.status == "planned" and not plan.steps and plan.disassembly is not None:
        problems = check_disassembly(assembly, plan.disassembly)
        return CheckResult(tuple(f"sequence: {p}" for p in problems), 0)
    return check_two_arm_plan(
        plan, assembly, tool_length_m=plan.tool_length_m, cup_diameter_m=plan.cup_diameter_m
    )
