"""The cell of a plan, for ``view``, ``validate`` and ``export``: the one its
plan.json records (``workcell.cell``, written by ``robot.cell_record``), or the
paper's for older plans."""

from __future__ import annotations

from typing import Any

import numpy as np

from furniplan.cell.file import cell_from_dict
from furniplan.plan import Plan
from furniplan.robot.arm import arm_model
from furniplan.robot.tool import VacuumTool
from furniplan.robot.tool_specs import tool_from_dict
from furniplan.robot.workcell import ArmMount, Workcell, default_workcell, pedestal_radius_m


def plan_cell(plan: Plan) -> Workcell | None:
    """The cell ``plan`` was planned in: its recorded cell (2.3), else the paper's with
    the plan's models; the plan's own base poses and tools. None without arms."""
    if not plan.arm_model or not plan.T_world_base:
        return None
    if plan.cell:
        cell = cell_from_dict(plan.cell, source=f"plan {plan.assembly!r}: workcell.cell")
    else:
        bases = {name: T[:3, 3].tolist() for name, T in plan.T_world_base.items()}
        cell = default_workcell(plan.arm_model, bases=bases)
        models = {a: arm_model(plan.model_of(a)) for a in plan.T_world_base}
        cell = _replace(
            cell,
            models=tuple(models.items()),
            pedestals=tuple((a, pedestal_radius_m(m)) for a, m in models.items()),
        )
    mounts = tuple(
        ArmMount(m.name, np.asarray(plan.T_world_base[m.name], dtype=float)) for m in cell.mounts
    )
    tools = {a: tool_from_dict(rec) for a, rec in plan.tools.items() if a in plan.T_world_base}
    tool = VacuumTool(length_m=plan.tool_length_m, cup_diameter_m=plan.cup_diameter_m)
    return _replace(cell, mounts=mounts, tool=tool, tools=tuple(tools.items()))


def _replace(cell: Workcell, **changes: Any) -> Workcell:
    from dataclasses import replace

    return replace(cell, **changes)
