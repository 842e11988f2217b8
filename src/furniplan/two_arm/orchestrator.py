"""The one loop of two-arm planning: resting pose × assembly order × attempt.

Arm A places the first part and holds it; arm B places the second and holds
it while A lets go; and so on, alternating. Before any motion, the reach
report checks every part against both arms. Then per part a grasp is chosen
(ranked grasps whose tool is free of the parts placed before, those also free
of the next part first, tool pointing away from the arm's base or down;
reachable all along the finishing path), every part is staged beside its arm,
and the placements are planned in order. A holding arm that stands in the next
part's way moves its grip to a placed part out of the way (``regrasp``, the
paper's future-work grasp planner).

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
placement (the paper's loop). When the assembly may be turned
(``orientation="auto"``, no staging file), its resting poses with a disassembly
take turns, a few failed orders each (``pose_turns.py``): a table laid on its
side may be beyond the arms where, upside down, it is not.

Every planner below returns a plan or a ``Failure`` with its status; this module
turns them into the next thing to try, and ``outcome.error_of`` into the answer.
The pieces: ``grasp_choice.py`` (grasps ranked and usable per arm), ``choices.py``
(what an attempt varies, and the next change after a failure), ``attempt.py``
(one attempt), ``step_cache.py`` (placements reused across attempts),
``arm_staging.py`` and ``staging.py`` (where the parts wait), ``placement.py``
(one placement) and ``failures.py`` (the failures of one attempt).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import partial

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline as command_deadline
from furniplan.config import PlanConfig
from furniplan.deadline import Termination
from furniplan.errors import FurniplanError
from furniplan.geometry.assembly import Assembly
from furniplan.geometry.contacts import ContactGraph, analyse_contacts
from furniplan.plan import Plan
from furniplan.robot.tool import ParallelJawTool
from furniplan.robot.workcell import Workcell
from furniplan.sequence.memo import SequenceMemo
from furniplan.sequence.plan import DisassemblyPlan
from furniplan.sequence.planner import Exclusions, plan_disassembly
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.arm_staging import staging_problem
from furniplan.two_arm.attempt import Attempt, attempt
from furniplan.two_arm.caches import PlanCaches
from furniplan.two_arm.choices import Choices, first_arm, next_choice
from furniplan.two_arm.failures import StepFailed
from furniplan.two_arm.grasp_choice import GraspChoice
from furniplan.two_arm.outcome import Failure, Status, failure_of, out_of_work, refusal
from furniplan.two_arm.plan_record import planned, with_tool_changes
from furniplan.two_arm.problem import Problem
from furniplan.two_arm.reach import check_grasp_reach, check_part_distance
from furniplan.two_arm.steadiness import SimulateStage, confirm_steady
from furniplan.two_arm.step_cache import StepCache
from furniplan.two_arm.tool_changes import ChangeOffer, Tooling

MAX_ORDERS_SHOWN = 3


@dataclass(frozen=True, eq=False)
class ArmRequest:
    """What to plan the arms for: the assembly as given (not yet turned), its contact
    graph (None: analysed when needed), the options, the cell, and the staged poses
    given by the user (part → (4, 4) ``T_world_part``; None: staged by the planner);
    ``simulate``: the simulator that confirms the steps a plan leaves to statics
    (``steadiness.confirm_steady``; None: the quasi-static screen alone);
    ``changes``: the tools the arms may change between (``tool_changes.py``; None:
    each arm keeps the cell's tool); ``grasp_memo``: the grasp tests' answers kept by
    content across its orders and poses (``GraspChoice``); ``sequence_memo``: what the
    disassembly planner found for the assembly that no exclusion changes, for its
    calls for another order or pose (``sequence/memo.py``; give the one the first
    sequence was planned with, to share its work too)."""

    assembly: Assembly
    contacts: ContactGraph | None
    config: PlanConfig
    workcell: Workcell
    staging: Mapping[str, NDArray[np.float64]] | None = None
    simulate: SimulateStage | None = None
    changes: ChangeOffer | None = None
    grasp_memo: dict[bytes, bool] = field(default_factory=dict, repr=False)
    sequence_memo: SequenceMemo = field(default_factory=SequenceMemo, repr=False)


def plan_orders(
    request: ArmRequest, sequence: DisassemblyPlan, termination: Termination
) -> Plan | Failure:
    """Both arms' motions in ``sequence``'s order, or, when no choice of arms and
    grasps places every part in it, in another order that avoids the placement that
    failed (the paper's loop), until none is left."""
    out = continue_orders(request, OrderSearch(sequence, termination))
    assert out is not None  # with no limit on the orders, the search ends
    return out


@dataclass(eq=False)
class OrderSearch:
    """The orders of one resting pose tried so far, to go on with: the order to try
    next (``sequence``; when ``resequence``, the sequence planner is first asked for
    another avoiding the placements ``forbidden``), the pose's own ``termination``
    (its work budget), the orders' failures and whether a budget cut one."""

    sequence: DisassemblyPlan
    termination: Termination
    forbidden: set[tuple[frozenset[str], str]] = field(default_factory=set)
    failures: list[str] = field(default_factory=list)
    budget: bool = False
    resequence: bool = False
    started_s: float = field(default_factory=time.perf_counter)


def continue_orders(
    request: ArmRequest, search: OrderSearch, max_failed: int | None = None
) -> Plan | Failure | None:
    """``plan_orders`` from where ``search`` stands; None once ``max_failed`` more
    orders have failed (``search`` then holds where to go on from)."""
    termination, failed_before = search.termination, len(search.failures)
    while True:
        if search.resequence:
            exclude = Exclusions(forbidden=frozenset(search.forbidden))
            seq = sequence_for(request, exclude, termination)
            if isinstance(seq, Failure):
                return _no_other_order(seq, _orders_text(search.failures), search.budget,
                                       termination)  # fmt: skip
            search.sequence, search.resequence = seq, False
        progress = Progress(search.started_s, len(search.failures))
        out = plan_attempts(request, search.sequence, termination, progress)
        if isinstance(out, Plan):
            return out
        if out.status is Status.TIMEOUT or out.reach == "pose":
            return out
        search.failures.append(f"order {len(search.failures) + 1}: {out.summary}")
        search.budget |= out.status is Status.BUDGET
        # Out of time is not a proof: exit 3, saying what was tried.
        if termination.passed():
            return failure_of(termination.timeout(_orders_text(search.failures)))
        if termination.over_budget():
            return out_of_work(termination, _orders_text(search.failures))
        order = search.sequence.assembly_order
        search.forbidden.add((frozenset(order[: out.step + 1]), order[out.step]))
        search.resequence = True
        if max_failed is not None and len(search.failures) - failed_before >= max_failed:
            return None


def _no_other_order(seq: Failure, orders: str, budget: bool, termination: Termination) -> Failure:
    """The answer when the sequence planner finds no other order (``seq``) after the
    arms failed in ``orders``."""
    if seq.status is Status.BUDGET:
        # Another order may exist past the sequence search's sampling budget.
        text = f"{orders}; no other assembly order was found, not proven impossible: {seq.text}"
        return Failure(Status.BUDGET, text, text, phase=seq.phase)
    if seq.status is Status.TIMEOUT:
        return failure_of(termination.timeout(orders))
    return refusal(
        f"{orders}; no other assembly order avoids the placements that failed: {seq.summary}",
        budget,
    )


def sequence_for(
    request: ArmRequest, exclude: Exclusions, termination: Termination
) -> DisassemblyPlan | Failure:
    """Another disassembly of the request's assembly, avoiding ``exclude``."""
    try:
        return plan_disassembly(
            request.assembly, request.config, contacts=request.contacts, exclude=exclude,
            termination=termination, memo=request.sequence_memo,
        )  # fmt: skip
    except FurniplanError as err:
        return failure_of(err)


@dataclass(frozen=True)
class Progress:
    """How far the planning of the arms has come, for the plan's stats: when it
    started (``time.perf_counter()``) and how many orders failed before."""

    started_s: float
    orders_failed: int = 0


def plan_attempts(
    request: ArmRequest,
    sequence: DisassemblyPlan,
    termination: Termination,
    progress: Progress | None = None,
) -> Plan | Failure:
    """Both arms' motions in ``sequence``'s order, trying the choices of arms and
    grasps in turn."""
    progress = progress or Progress(time.perf_counter())
    motion: ArmMotion | None = None
    try:
        problem = _problem(request, sequence)
        motion = ArmMotion(problem)
        tooling = None
        if request.changes is not None:
            tooling = Tooling(motion, request.changes, _fresh_run)
        grasps = GraspChoice(motion, request.grasp_memo)
        run = Attempt(motion, PlanCaches(), grasps, StepCache(), tooling)
        checked = _check_grasps_and_reach(run)
        if checked is not None:
            return checked
        out = _attempts(run, request.staging, termination)
    except FurniplanError as err:
        # The reach report's proofs, and the deadline: no order changes them.
        return failure_of(err)
    finally:
        if motion is not None:
            termination.spent.checks += motion.stats.work()
    if isinstance(out, Failure):
        return out
    steps, events = out
    stats = {
        "planning_time_s": time.perf_counter() - progress.started_s,
        "orders_failed": float(progress.orders_failed),
    }
    plan = planned(motion, steps, events, stats)
    if run.tooling is not None and run.tooling.last is not None:
        plan = with_tool_changes(plan, run.tooling.last, request.workcell, run.tooling.offer.tools)
    if request.simulate is None:
        return plan
    return confirm_steady(motion.problem, plan, request.simulate)


def _fresh_run(motion: ArmMotion) -> Attempt:
    """An attempt of ``motion`` with nothing planned yet."""
    return Attempt(motion, PlanCaches(), GraspChoice(motion), StepCache())


def _attempts(
    run: Attempt, staging: Mapping[str, NDArray[np.float64]] | None, termination: Termination
) -> tuple[list, list] | Failure:
    """The steps and events of the first attempt that places every part, changing one
    choice after each failure (``choices.next_choice``); the failure when none is left."""
    motion = run.motion
    choices = Choices(first=first_arm(motion, run.caches, run.grasps))
    history: dict[int, list[str]] = {}
    budget = False
    while True:
        out = attempt(run, choices, staging)
        if not isinstance(out, StepFailed):
            return out
        f = out
        history.setdefault(f.index, []).append(f"arm {f.arm}: {f.cause}")
        budget |= f.budget
        if termination.passed():
            return failure_of(termination.timeout(_failure_text(f, history)), reach="order")
        if termination.over_budget(motion.stats.work()):
            return out_of_work(termination, _failure_text(f, history))
        here = run.run_of(f.index)  # with tool changes: the tools of the failed step
        if not next_choice(here.motion, here.caches, here.grasps, choices, f):
            never = here.grasps.held_in_no_order(f.part)
            if never is not None:
                # Jaw grasps are a random sample: their end proves nothing. A cup's
                # points are a grid over every flat face, taken as all there are.
                wc = motion.problem.workcell
                sampled = any(isinstance(wc.tool_of(a), ParallelJawTool) for a in wc.arm_names)
                return refusal(never, sampled, reach="pose")
            unproven = budget or choices.passed_over
            return refusal(_failure_text(f, history), unproven, step=f.index)
        motion.stats.restarts += 1


def _problem(request: ArmRequest, sequence: DisassemblyPlan) -> Problem:
    """The problem of planning ``sequence``: the assembly turned into the plan's frame
    by the plan's own ``T_world_assembly``, with its contacts (those the sequence memo
    keeps for the pose, analysed once for all its orders; else those given, when the
    turn is none)."""
    assembly = request.assembly
    T = sequence.T_world_assembly
    kept = request.sequence_memo.posed(T, request.config)
    contacts: ContactGraph | None
    if kept is not None:
        turned = kept.assembly
        contacts = kept.contacts if isinstance(kept.contacts, ContactGraph) else None
    else:
        turned = assembly.transformed(T)
        contacts = request.contacts if turned is assembly else None
    first = sequence.assembly_order[0]
    if not np.allclose(sequence.final_pose(first), turned.part(first).T_world_part, atol=1e-6):
        raise ValueError(
            "the disassembly plan does not belong to this assembly (give the assembly "
            "as it was given to plan_disassembly)"
        )
    if contacts is None:
        contacts = analyse_contacts(turned, request.config.tolerances)
    return Problem.build(turned, contacts, sequence, request.workcell, request.config)


def _check_grasps_and_reach(run: Attempt) -> Failure | None:
    """Every part has a grasp, within reach of an arm at its final pose, before any
    order is tried: the failure naming the first part that has none (a missing grasp
    fails this order; the reach report raises, for every order)."""
    problem, grasps = run.motion.problem, run.grasps
    order, workcell = problem.order, problem.workcell
    with run.motion.stats.timed("reach"):
        check_part_distance(problem.assembly, problem.sequence, workcell)
        if run.tooling is not None:
            return None  # each part's grasps are those of the tool its arm takes for it
        for k, name in enumerate(order):
            command_deadline.check(f"grasps and reach of {k} of {len(order)} parts checked")
            none = grasps.no_grasp_text(name)
            if none is not None:
                return refusal(none[0], budget=not none[1], step=k)
            stage: Callable = partial(staging_problem, problem, name)
            check_grasp_reach(
                name, {a: grasps.candidates(name, a) for a in workcell.arm_names},
                problem.sequence, workcell, stage,
            )  # fmt: skip
    return None


def _orders_text(failures: list[str]) -> str:
    """The first orders' failures, and how many more failed (each names its step)."""
    shown = "; ".join(failures[:MAX_ORDERS_SHOWN])
    more = len(failures) - MAX_ORDERS_SHOWN
    return shown if more <= 0 else f"{shown}; and {more} more orders failed"


def _failure_text(f: StepFailed, history: Mapping[int, list[str]]) -> str:
    tried = history.get(f.index, [])
    causes = "; ".join(dict.fromkeys(tried[-4:]))
    return f"step {f.index + 1} (placing part {f.part!r}) failed: {causes}"
