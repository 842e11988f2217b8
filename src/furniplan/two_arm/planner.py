"""``plan_two_arm_assembly``: the paper's Alg. 3 and 4 for two arms, for one
disassembly plan (the loop over orders and attempts is ``orchestrator.py``)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from furniplan import phase_clock
from furniplan.config import PlanConfig
from furniplan.deadline import Termination
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.contacts import ContactGraph
from furniplan.plan import Plan
from furniplan.robot.workcell import Workcell
from furniplan.sequence.plan import DisassemblyPlan
from furniplan.two_arm.change_choice import plan_with_tools
from furniplan.two_arm.graspable import check_graspable, workcell_for
from furniplan.two_arm.orchestrator import ArmRequest, plan_orders
from furniplan.two_arm.outcome import error_of

_DEFAULT_CONFIG = PlanConfig()


@phase_clock.timed("arms")
def plan_two_arm_assembly(
    assembly: Assembly,
    disassembly_plan: DisassemblyPlan,
    workcell: Workcell | None = None,
    config: PlanConfig = _DEFAULT_CONFIG,
    *,
    contacts: ContactGraph | None = None,
    staging: Mapping[str, NDArray[np.float64]] | None = None,
) -> Plan:
    """Plan both arms' motions to assemble ``assembly`` in the order of ``disassembly_plan``.

    assembly: as given to ``plan_disassembly`` for that plan; the arms plan in the
        plan's world, ``assembly.transformed(disassembly_plan.T_world_assembly)``.

    workcell: the arms and tools (default: the paper's cell with the tools of
        ``config.tools``, a cup of ``config.cup_diameter_m``; with ``--tool auto``,
        the first pair of the offer that plans, ``tool_choice.py``).
    contacts: the contact graph of ``assembly`` as given (for grasp explanations;
        analysed when omitted, or when the plan moves the assembly).
    staging: part → (4, 4) staged ``T_world_part`` (default: ``stage_parts``).

    A part no tool grasps even alone is refused at once. When a step fails for every
    grasp and arm, the disassembly planner is asked for another order that avoids it
    (the paper's loop), until it has none or ``config.timeout_s`` has passed.
    Raises ``NoPlanPossible`` naming the failing steps and their causes when
    every failure was proven, ``BudgetExhausted`` when a joint-space search or
    the resequencing's removal search ran out of its sampling budget, and
    ``PlanningTimeout`` (what was tried) when ``config.timeout_s`` or the
    command's deadline passes first.
    """
    termination = Termination.within(config.timeout_s)
    if workcell is not None:
        config = config.with_tools({a: workcell.tool_of(a).spec for a in workcell.arm_names})
    else:
        workcell = workcell_for(config)
    cover = check_graspable(assembly, config, workcell if config.tools else None)
    request = ArmRequest(assembly, contacts, config, workcell, staging)
    out = plan_with_tools(request, disassembly_plan, termination, cover, plan_orders)
    if isinstance(out, Plan):
        return out
    raise error_of(out)


__all__ = ["plan_two_arm_assembly"]
