"""Which tool each arm carries along the plan (``plan_with_tools``): the tools
``--tool`` fixes, else a pair of the offer (``tool_choice``), or, in a cell with tool
changers, tools changed between placements (``tool_changes``) when that lets the arms
alternate where the best fixed pair cannot, or when no fixed pair plans."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from functools import cache, partial

from furniplan.deadline import Termination
from furniplan.geometry.contacts import analyse_contacts
from furniplan.plan import Plan, ToolChoice
from furniplan.robot.tool import Tool
from furniplan.robot.tool_specs import tool_from_dict
from furniplan.robot.workcell import Workcell
from furniplan.sequence.plan import DisassemblyPlan
from furniplan.two_arm.graspable import Coverage, arm_offer
from furniplan.two_arm.hold_reach import HoldScene, LazyHolds
from furniplan.two_arm.orchestrator import ArmRequest
from furniplan.two_arm.outcome import Failure, Status
from furniplan.two_arm.tool_changes import ChangeOffer
from furniplan.two_arm.tool_choice import (
    PAIR_BUDGETS,
    PlanPair,
    RankedPairs,
    ToolPair,
    plan_tool_pairs,
)

Level = Callable[[ArmRequest, DisassemblyPlan, Termination], Plan | Failure]
"""One level of the orchestrator: ``plan_poses`` or ``plan_orders``."""


def plan_with_tools(
    request: ArmRequest,
    sequence: DisassemblyPlan,
    termination: Termination,
    cover: Coverage,
    level: Level,
) -> Plan | Failure:
    """``level``'s plan for ``request``: with its cell's tools when ``--tool`` fixes them,
    else with the first pair of the offer that plans (``cover``: the offer's table)."""
    config = request.config
    if config.tools is not None:
        return level(request, sequence, termination)

    def plan_pair(tools: Mapping[str, Tool], budget: Termination) -> Plan | Failure:
        cell = request.workcell.with_tools(tools)
        return level(replace(request, workcell=cell), sequence, budget)

    cell = request.workcell
    holds = LazyHolds(cache(partial(_hold_scene, request, sequence)), cover.tools, cell.arm_names)
    offers = {a: [t.spec for t in arm_offer(config, cell, a)] for a in cell.arm_names}
    pairs = RankedPairs(cover, cell.arm_names, holds, offers)
    changes = change_offer(cell, cover, offers)
    if changes is None:
        return plan_tool_pairs(pairs, cover, plan_pair, termination)

    def plan_changes(budget: Termination) -> Plan | Failure:
        return level(replace(request, changes=changes), sequence, budget)

    return plan_with_changes(
        pairs, cover, (plan_pair, plan_changes), changes, sequence.assembly_order, termination
    )


def change_offer(
    cell: Workcell, cover: Coverage, offers: Mapping[str, Sequence[str]]
) -> ChangeOffer | None:
    """What the arms may change between in ``cell``: an arm with a tool changer the
    tools on its stand, one without the tool of its offer that picks up most parts
    (the first on a tie); None when no arm has a changer."""
    if all(cell.changer_of(a) is None for a in cell.arm_names):
        return None
    tools = {t.spec: t for t in cover.tools}

    def picks(part: str, spec: str) -> bool:
        return cover.picks(part, tools[spec])

    specs: dict[str, tuple[str, ...]] = {}
    for arm in cell.arm_names:
        changer = cell.changer_of(arm)
        if changer is not None:
            specs[arm] = tuple(s for s in changer.tools if s in tools)
        else:
            own = [s for s in offers[arm] if s in tools]
            best = max(own, key=lambda s: (sum(picks(p, s) for p in cover.parts), -own.index(s)))
            specs[arm] = (best,)
    return ChangeOffer(specs, picks, tools)


def _alternates(
    order: Sequence[str], arms: Sequence[str], picks: Callable[[str, str], bool]
) -> bool:
    """Whether the arms, alternating from one or the other, each pick up every part
    they place: ``picks(part, arm)``."""
    for start in range(len(arms)):
        turn = [arms[(start + i) % len(arms)] for i in range(len(order))]
        if all(picks(p, a) for p, a in zip(order, turn, strict=True)):
            return True
    return False


def plan_with_changes(
    pairs: Sequence[ToolPair],
    cover: Coverage,
    planners: tuple[PlanPair, Callable[[Termination], Plan | Failure]],
    changes: ChangeOffer,
    order: Sequence[str],
    termination: Termination,
) -> Plan | Failure:
    """With tool changers: the plan with tool changes first when the arms, changing,
    alternate in ``order`` (each holding while the other places) where the best pair of
    fixed tools cannot (or no pair picks up every part), then the fixed pairs; else the
    fixed pairs first, and tool changes only when none of them plans."""
    plan_pair, plan_changes = planners
    arms = tuple(changes.specs)
    best = pairs[0] if len(pairs) else None
    fixed_alternate = best is not None and not best.uncovered and _alternates(
        order, arms, lambda p, a: cover.picks(p, best.tools[a])
    )  # fmt: skip
    # Asked only when the fixed pair does not alternate: it may search every tool's grasps.
    changing_alternate = not fixed_alternate and _alternates(
        order, arms, lambda p, a: any(changes.picks(p, s) for s in changes.specs[a])
    )
    budget = Termination(termination.at_s, termination.timeout_s, PAIR_BUDGETS[-1])
    if changing_alternate:
        out = plan_changes(budget)
        if isinstance(out, Plan):
            return _with_changes_choice(out, ())
        if out.status is Status.TIMEOUT:
            return out
        fixed = plan_tool_pairs(pairs, cover, plan_pair, termination)
        if isinstance(fixed, Plan) and fixed.tool_choice is not None:
            rejected = (("with tool changes", out.status.value, out.summary),)
            choice = fixed.tool_choice
            return replace(fixed, tool_choice=ToolChoice(choice.chosen, rejected + choice.rejected))
        return fixed
    fixed = plan_tool_pairs(pairs, cover, plan_pair, termination)
    if isinstance(fixed, Plan) or fixed.status is Status.TIMEOUT:
        return fixed
    out = plan_changes(budget)
    if isinstance(out, Plan):
        return _with_changes_choice(out, (("every pair of fixed tools", fixed.status.value,
                                           fixed.summary),))  # fmt: skip
    if out.status is Status.TIMEOUT:
        return out
    text = f"{fixed.text}; with tool changes: {out.summary}"
    unproven = Status.BUDGET if Status.BUDGET in (fixed.status, out.status) else fixed.status
    return replace(fixed, status=unproven, text=text)


def _with_changes_choice(plan: Plan, rejected: tuple[tuple[str, str, str], ...]) -> Plan:
    """``plan``'s tool choice: its tools at the start, then each change
    ("A=suction:30,B=suction:30; A takes 2f85 at step 3")."""
    start = ",".join(f"{a}={tool_from_dict(rec).spec}" for a, rec in sorted(plan.tools.items()))
    moves = []
    for e in plan.tool_changes:
        step = next((st for st in plan.steps if st.start_s <= e.time_s <= st.end_s), None)
        where = "" if step is None else f" at step {step.index + 1}"
        moves.append(f"{e.arm} takes {e.tool}{where}")
    chosen = start + ("; " + ", ".join(moves) if moves else "")
    return replace(plan, tool_choice=ToolChoice(chosen, rejected))


def _hold_scene(request: ArmRequest, sequence: DisassemblyPlan) -> HoldScene:
    """Where ``hold_reach`` works: in ``sequence``'s resting pose."""
    turned = request.assembly.transformed(sequence.T_world_assembly)
    contacts = request.contacts
    if contacts is None or turned is not request.assembly:
        contacts = analyse_contacts(turned, request.config.tolerances)
    return HoldScene(turned, contacts, sequence, request.config, request.workcell)
