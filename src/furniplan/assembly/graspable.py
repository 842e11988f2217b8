"""Refuse at once a part that no tool on the arms can grasp, whatever the order.

Each part is tried alone, far above the floor, with every tool the arms
carry: with nothing placed around it and no floor under it, a part without a
grasp has none in any assembly order or orientation, so searching orders
cannot help. The refusal names the part and each tool's numbers. It is a
proof (``NoPlanPossible``, exit 2) only when every tool's reason is a fact of
the part and the tool (no flat face wide enough for the cup, no opposite faces
within the stroke, heavier than the grip holds); when some tool only ran out
of the grasps it samples (every one tried collides), it is ``BudgetExhausted``
(exit 3), saying what was tried.

A grasp is of use only if the part can wait on the floor to be picked with it
(``staging.resting_rotation``: stable, the tool's way in clear of the floor),
which depends on the part and the grasp alone, not on the order or the
orientation: a part with no such grasp by any tool is refused the same way, as
exit 3 (the grasps tried are a sample).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from furniplan import phase_clock
from furniplan.assembly.staging import resting_rotation
from furniplan.config import PlanConfig
from furniplan.errors import BudgetExhausted, NoPlanPossible
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.part import Part
from furniplan.robot.grasps import GraspCandidate
from furniplan.robot.tool import ParallelJawTool, Tool, VacuumTool, make_tool
from furniplan.robot.tool_grasps import friction_of, no_tool_grasp_proof, tool_grasps
from furniplan.robot.workcell import Workcell, default_workcell

_ALOFT_M = 10.0  # far above the floor: nothing but the part itself is in the way


def workcell_for(config: PlanConfig) -> Workcell:
    """The paper's cell with the tools ``config`` names per arm (``--tool``, ``--cup``)."""
    cup = VacuumTool(cup_diameter_m=config.cup_diameter_m)
    tools = {a: make_tool(name, config.cup_diameter_m) for a, name in config.tools}
    return default_workcell(tool=cup, tools=tools)


def _tools(workcell: Workcell) -> list[Tool]:
    seen: dict[str, Tool] = {}
    for a in workcell.arm_names:
        tool = workcell.tool_of(a)
        seen.setdefault(tool.name, tool)
    return list(seen.values())


def ungraspable(assembly: Assembly, workcell: Workcell, config: PlanConfig) -> str:
    """Why some part has no grasp by any tool even alone; "" when every part has one."""
    return _ungraspable(assembly, workcell, config)[1]


def _ungraspable(
    assembly: Assembly, workcell: Workcell, config: PlanConfig
) -> tuple[str, str, bool]:
    """(part, reason, proven): the first part that has no grasp by any tool even alone
    that it can also be picked up from the floor with, why, and whether every tool's
    reason is proven; ("", "", False) when every part has one."""
    friction = friction_of(config)
    for part in assembly.parts:
        T = part.T_world_part.copy()
        T[2, 3] += _ALOFT_M
        alone = replace(part, T_world_part=T)
        solo = Assembly(assembly.name, assembly.source, (alone,), np.eye(4), assembly.units)
        whys, proven = [], True
        for tool in _tools(workcell):
            found = tool_grasps(tool, alone, solo, present=(), seed=config.seed, friction=friction)
            if found:
                why = _no_rest(tool, alone, found)
                if not why:
                    break
                whys.append(why)
                proven = False  # the grasps tried are a sample of where it is held
                continue
            why, sure = no_tool_grasp_proof(tool, alone, solo, present=(), friction=friction)
            whys.append(why)
            proven &= sure
        else:
            return (
                part.name,
                (
                    f"no tool grasps part {part.name!r} even with nothing else placed, so no "
                    "assembly order can help: " + "; ".join(whys)
                ),
                proven,
            )
    return "", "", False


def _no_rest(tool: Tool, part: Part, grasps: tuple[GraspCandidate, ...]) -> str:
    """Why the part can wait on the floor for none of ``tool``'s ``grasps``; "" when it
    can for one."""
    jaws = tool if isinstance(tool, ParallelJawTool) else None
    cup = tool if isinstance(tool, VacuumTool) else None
    first = ""
    for c in grasps:
        try:
            resting_rotation(part, c.grasp, jaws=jaws, cup=cup)
        except NoPlanPossible as err:
            first = first or err.reason
            continue
        return ""
    return (
        f"part {part.name!r}: none of the {len(grasps)} grasps of the {tool.label} lets it "
        f"wait on the floor to be picked up; the first: {first}"
    )


@phase_clock.timed("grasps")
def check_graspable(
    assembly: Assembly, config: PlanConfig, workcell: Workcell | None = None
) -> None:
    """Raise ``NoPlanPossible`` when some part provably has no grasp by any tool, and
    ``BudgetExhausted`` when none of the grasps sampled works (see module)."""
    cell = workcell_for(config) if workcell is None else workcell
    part, why, proven = _ungraspable(assembly, cell, config)
    if not why:
        return
    if proven:
        raise NoPlanPossible(why, part=part)
    raise BudgetExhausted(
        f"no plan found: {why}; not proven impossible: only a finite sample of grasps was tried",
        "checking every part has a grasp",
        why,
        part=part,
    )
