"""The ``Plan`` of a finished attempt: its steps and events with the cell, the tools
and the counters of the work done."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

from furniplan.plan import Event, Plan, Step
from furniplan.robot.cell_record import cell_to_dict
from furniplan.robot.tool import Tool
from furniplan.robot.workcell import Workcell
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.tool_changes import Schedule


def planned(
    motion: ArmMotion,
    steps: Sequence[Step],
    events: Sequence[Event],
    extra_stats: Mapping[str, float],
) -> Plan:
    """The plan of ``steps`` and ``events`` (``extra_stats``: counters known to the
    caller, such as the planning time)."""
    problem = motion.problem
    workcell = problem.workcell
    return Plan(
        status="planned",
        assembly=problem.assembly.name,
        source=problem.assembly.source,
        arm_model=workcell.arm.name,
        arm_models=workcell.arm_models,
        cell=cell_to_dict(workcell),
        T_world_base={a: workcell.mount(a).T_world_base.copy() for a in workcell.arm_names},
        disassembly=problem.sequence,
        steps=tuple(steps),
        events=tuple(sorted(events, key=lambda e: e.time_s)),
        stats={**_stats(motion), **extra_stats},
        tool_length_m=workcell.tool.length_m,
        cup_diameter_m=workcell.tool.cup_diameter_m,
        tools={a: workcell.tool_of(a).to_dict() for a in workcell.arm_names},
        blueprint_units=problem.assembly.units,
        blueprint_scale=problem.assembly.scale,
        density_kg_m3=problem.config.density_kg_m3,
        vacuum_kpa=problem.config.vacuum_kpa,
    )


def with_tool_changes(
    plan: Plan, sched: Schedule, cell: Workcell, tools: Mapping[str, Tool]
) -> Plan:
    """``plan`` (recorded with its first attempt's tools) with the tools of ``sched``
    (``tools``: spec → tool): each arm's tool at the start, every tool it carries, the
    cell with the first."""
    first = {a: tools[s] for a, s in sched.first_tools().items()}
    carried = {a: {s: tools[s].to_dict() for s in specs} for a, specs in sched.arm_tools().items()}
    changed = any(len(specs) > 1 for specs in carried.values())
    return replace(
        plan,
        cell=cell_to_dict(cell.with_tools(first)),
        tools={a: t.to_dict() for a, t in first.items()},
        arm_tools=carried if changed else {},
        steps=plan.steps if changed else tuple(replace(st, tools={}) for st in plan.steps),
    )


def _stats(motion: ArmMotion) -> dict[str, float]:
    s = motion.stats
    out: dict[str, float] = {
        "rrt_queries": float(s.rrt_queries),
        "rrt_failures": float(s.rrt_failures),
        "direct_joint_paths": float(s.direct_paths),
        "collision_checks": float(s.counters.checks),
        "restarts": float(s.restarts),
        "regrasps": float(s.regrasps),
        "holds_taken": float(s.holds_taken),
    }
    for phase, n in s.counters.by_phase.items():
        out[f"checks_{phase}"] = float(n)
    for phase, t in s.time_s.items():
        out[f"time_{phase}_s"] = t
    out["pair_tests"] = float(sum(a.pair_tests for a in motion.arms.values()))
    return out
