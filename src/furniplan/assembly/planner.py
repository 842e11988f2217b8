"""``plan_two_arm_assembly``: the paper's Alg. 3 and 4 for two arms.

Arm A places the first part and holds it; arm B places the second and holds
it while A lets go; and so on, alternating. Before any motion, the reach
report checks every part against both arms. Then per part a grasp is chosen
(ranked suction grasps whose tool is free of the parts placed before, those
also free of the next part first, tool pointing away from the arm's base or
down; reachable all along the finishing path), every part is staged beside
its arm, and the placements are planned in order. A holding arm that stands
in the next part's way moves its grip to a placed part out of the way
(``regrasp``, the paper's future-work grasp planner).

The first arm is the one whose hold of the first part leaves the other arm a
way to bring the second home (``choices.first_arm``; arm A when both or neither
do). When a placement fails: its other IK branches (inside ``place_part``), then a
regrasp by the holding arm before it (only when that arm may be in the way and
has not already tried), then the step's other grasps (passing over those whose
every insert the holding arm surely blocks where it stands), then (early in the
order, once) starting with arm B, then the other arm for that step (roles
swapped, the alternation continuing after it; when the swap was for a holder in
the way, each later step whose previous part no hold of its arm leaves the
alternating arm a way for goes to that same arm at once). Each change replans from
the start, reusing every placement whose inputs did not change (or whose
motions keep clear of the parts staged elsewhere). When all fail, the
disassembly planner is asked for another order that avoids the failed
placement (the paper's loop, ``forbidden``); ``NoPlanPossible`` names every
order's failing step and causes when it has none left.

This module holds those two loops (orders, then attempts of one order). The
pieces: ``grasp_choice.py`` (grasps ranked and usable per arm), ``choices.py``
(what an attempt varies, and the next change after a failure), ``attempt.py``
(one attempt), ``step_cache.py`` (placements reused across attempts),
``arm_staging.py`` and ``staging.py`` (where the parts wait), ``placement.py``
(one placement) and ``failures.py`` (the failures, as typed values).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import replace
from functools import partial

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline as command_deadline
from furniplan import phase_clock
from furniplan.assembly.arm_staging import staging_problem
from furniplan.assembly.attempt import attempt
from furniplan.assembly.choices import Choices, first_arm, next_choice
from furniplan.assembly.context import PlanContext
from furniplan.assembly.failures import OrderFailed, StepFailed
from furniplan.assembly.grasp_choice import GraspChoice
from furniplan.assembly.graspable import check_graspable, workcell_for
from furniplan.assembly.reach import check_grasp_reach, check_part_distance
from furniplan.assembly.step_cache import StepCache
from furniplan.config import PlanConfig
from furniplan.deadline import deadline_for, timeout_error
from furniplan.errors import BudgetExhausted, NoPlanPossible, PlanningTimeout
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.contacts import ContactGraph
from furniplan.plan import Plan
from furniplan.robot.tool import ParallelJawTool
from furniplan.robot.workcell import Workcell
from furniplan.sequence.plan import DisassemblyPlan
from furniplan.sequence.planner import plan_disassembly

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
    resequence: bool = True,
    check_tools: bool = True,
) -> Plan:
    """Plan both arms' motions to assemble ``assembly`` in the order of ``disassembly_plan``.

    assembly: as given to ``plan_disassembly`` for that plan; the arms plan in the
        plan's world, ``assembly.transformed(disassembly_plan.T_world_assembly)``.

    workcell: the arms and tools (default: the paper's cell with the tools of
        ``config.tools``, a cup of ``config.cup_diameter_m``).
    contacts: the contact graph of ``assembly`` as given (for grasp explanations;
        analysed when omitted, or when the plan moves the assembly).
    staging: part → (4, 4) staged ``T_world_part`` (default: ``stage_parts``).
    resequence: when a step fails for every grasp and arm, ask the disassembly
        planner for another order that avoids it (the paper's loop), until it
        has none or ``config.timeout_s`` has passed.
    check_tools: first refuse at once a part no tool grasps even alone.
    Raises ``NoPlanPossible`` naming the failing steps and their causes when
    every failure was proven, ``BudgetExhausted`` when a joint-space search or
    the resequencing's removal search ran out of its sampling budget, and
    ``PlanningTimeout`` (what was tried) when ``config.timeout_s`` or the
    command's deadline passes first.
    """
    t_start = time.perf_counter()
    deadline = deadline_for(config.timeout_s)
    if workcell is None:
        workcell = workcell_for(config)
    if check_tools:
        check_graspable(assembly, config, workcell)
    forbidden: set[tuple[frozenset[str], str]] = set()
    failures: list[str] = []
    budget = False
    plan = disassembly_plan
    while True:
        try:
            return _plan_order(assembly, plan, workcell, config, contacts, staging, deadline,
                               t_start, len(failures))  # fmt: skip
        except OrderFailed as err:
            failures.append(f"order {len(failures) + 1}: {err.reason}")
            budget |= err.budget
            if not resequence:
                raise _refusal(_orders_text(failures), budget) from None
            # Out of time is not a proof: exit 3, saying what was tried.
            if time.monotonic() > deadline:
                raise timeout_error(config.timeout_s, _orders_text(failures)) from None
            order = plan.assembly_order
            forbidden.add((frozenset(order[: err.index + 1]), order[err.index]))
            try:
                plan = plan_disassembly(
                    assembly,
                    replace(config, timeout_s=deadline - time.monotonic()),
                    contacts=contacts,
                    forbidden=frozenset(forbidden),
                )
            except BudgetExhausted as seq_err:
                # Another order may exist past the sequence search's sampling budget.
                text = (
                    _orders_text(failures)
                    + "; no other assembly order was found, not proven impossible: "
                    + str(seq_err)
                )
                raise BudgetExhausted(text, seq_err.phase, text) from None
            except PlanningTimeout:
                raise timeout_error(config.timeout_s, _orders_text(failures)) from None
            except NoPlanPossible as seq_err:
                raise _refusal(
                    _orders_text(failures)
                    + "; no other assembly order avoids the placements that failed: "
                    + seq_err.reason,
                    budget,
                ) from None


def _refusal(reason: str, budget: bool) -> NoPlanPossible | BudgetExhausted:
    """ "No Plan Possible" when every failure was proven; else no plan found, not proven."""
    if not budget:
        return NoPlanPossible(reason)
    return BudgetExhausted(
        f"{reason}; not proven impossible: a sampling budget ended it (a joint-space "
        "search's checks, the jaw grasps sampled, or a grasp passed over as blocked by "
        "where the holding arm stood in an earlier attempt)",
        "planning both arms",
        reason,
    )


def _in_plan_frame(
    assembly: Assembly,
    disassembly_plan: DisassemblyPlan,
    contacts: ContactGraph | None,
    config: PlanConfig,
) -> tuple[Assembly, ContactGraph]:
    """The assembly turned into the plan's frame by the plan's own ``T_world_assembly``,
    with its contacts (those given, when the turn is none)."""
    planned = assembly.transformed(disassembly_plan.T_world_assembly)
    first = disassembly_plan.assembly_order[0]
    if not np.allclose(
        disassembly_plan.final_pose(first), planned.part(first).T_world_part, atol=1e-6
    ):
        raise ValueError(
            "the disassembly plan does not belong to this assembly (give the assembly "
            "as it was given to plan_disassembly)"
        )
    if contacts is None or planned is not assembly:
        from furniplan.geometry.contacts import analyse_contacts

        contacts = analyse_contacts(planned, config.tolerances)
    return planned, contacts


def _check_grasps_and_reach(ctx: PlanContext, grasps: GraspChoice) -> None:
    """Every part has a grasp, within reach of an arm at its final pose, before any
    order is tried (raises ``OrderFailed`` naming the first part that has none)."""
    order = ctx.plan.assembly_order
    workcell = ctx.workcell
    with ctx.stats.timed("reach"):
        check_part_distance(ctx.assembly, ctx.plan, workcell)
        for k, name in enumerate(order):
            command_deadline.check(f"grasps and reach of {k} of {len(order)} parts checked")
            none = grasps.no_grasp_text(name)
            if none is not None:
                raise OrderFailed(none[0], k, budget=not none[1])
            check_grasp_reach(
                name,
                {a: grasps.candidates(name, a) for a in workcell.arm_names},
                ctx.plan,
                workcell,
                partial(staging_problem, ctx, name),
            )


def _plan_order(
    assembly: Assembly,
    disassembly_plan: DisassemblyPlan,
    workcell: Workcell,
    config: PlanConfig,
    contacts: ContactGraph | None,
    staging: Mapping[str, NDArray[np.float64]] | None,
    deadline: float,
    t_start: float,
    orders_failed: int,
) -> Plan:
    assembly, contacts = _in_plan_frame(assembly, disassembly_plan, contacts, config)
    ctx = PlanContext(assembly, disassembly_plan, workcell, config, contacts)
    grasps = GraspChoice(ctx, contacts)
    _check_grasps_and_reach(ctx, grasps)
    choices = Choices(first=first_arm(ctx, grasps))
    history: dict[int, list[str]] = {}
    cache = StepCache()
    budget = False
    while True:
        try:
            steps, events = attempt(ctx, grasps, choices, staging, cache)
            break
        except StepFailed as f:
            history.setdefault(f.index, []).append(f"arm {f.arm}: {f.cause}")
            budget |= f.budget
            if time.monotonic() > deadline:
                raise timeout_error(config.timeout_s, _failure_text(f, history)) from None
            if not next_choice(ctx, grasps, choices, f):
                never = grasps.held_in_no_order(f.part)
                if never is not None:
                    # Jaw grasps are a random sample: their end proves nothing. A cup's
                    # points are a grid over every flat face, taken as all there are.
                    sampled = any(
                        isinstance(ctx.workcell.tool_of(a), ParallelJawTool)
                        for a in ctx.workcell.arm_names
                    )
                    raise _refusal(never, sampled) from None
                unproven = budget or choices.passed_over
                raise OrderFailed(_failure_text(f, history), f.index, unproven) from None
            ctx.stats.restarts += 1
    stats = _stats(ctx, time.perf_counter() - t_start)
    stats["orders_failed"] = float(orders_failed)
    return Plan(
        status="planned",
        assembly=assembly.name,
        source=assembly.source,
        arm_model=workcell.arm.name,
        T_world_base={a: workcell.mount(a).T_world_base.copy() for a in workcell.arm_names},
        disassembly=disassembly_plan,
        steps=tuple(steps),
        events=tuple(sorted(events, key=lambda e: e.time_s)),
        stats=stats,
        tool_length_m=workcell.tool.length_m,
        cup_diameter_m=workcell.tool.cup_diameter_m,
        tools={a: workcell.tool_of(a).to_dict() for a in workcell.arm_names},
    )


MAX_ORDERS_SHOWN = 3


def _orders_text(failures: list[str]) -> str:
    """The first orders' failures, and how many more failed (each names its step)."""
    shown = "; ".join(failures[:MAX_ORDERS_SHOWN])
    more = len(failures) - MAX_ORDERS_SHOWN
    return shown if more <= 0 else f"{shown}; and {more} more orders failed"


def _failure_text(f: StepFailed, history: Mapping[int, list[str]]) -> str:
    tried = history.get(f.index, [])
    causes = "; ".join(dict.fromkeys(tried[-4:]))
    return f"step {f.index + 1} (placing part {f.part!r}) failed: {causes}"


def _stats(ctx: PlanContext, total_s: float) -> dict[str, float]:
    s = ctx.stats
    out: dict[str, float] = {
        "rrt_queries": float(s.rrt_queries),
        "rrt_failures": float(s.rrt_failures),
        "direct_joint_paths": float(s.direct_paths),
        "collision_checks": float(s.counters.checks),
        "restarts": float(s.restarts),
        "regrasps": float(s.regrasps),
        "planning_time_s": total_s,
    }
    for phase, n in s.counters.by_phase.items():
        out[f"checks_{phase}"] = float(n)
    for phase, t in s.time_s.items():
        out[f"time_{phase}_s"] = t
    out["pair_tests"] = float(sum(a.pair_tests for a in ctx.arms.values()))
    return out


__all__ = ["plan_two_arm_assembly"]
