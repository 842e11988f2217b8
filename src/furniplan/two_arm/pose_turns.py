"""The resting poses of two-arm planning, taken in turns.

With ``orientation="auto"`` and no staging given, the assembly may be planned
in any resting pose that has a disassembly. A pose where some part can only be
grasped in ways the arms cannot use (a bookshelf's divider standing between
the arms, its faces only reachable from inside the case) may have dozens of
orders, each failing in seconds, while the next pose (the case lying on its
back) plans at once. So a pose gets ``ORDERS_PER_TURN`` failed orders, then
the next pose its turn; once the sequence planner has no new pose, the poses
not yet done go on in turn, each from where it stopped, until one plans or
all are done. A pose whose first orders plan is planned as before.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from furniplan import phase_clock
from furniplan.deadline import Termination, WorkMeter
from furniplan.plan import Plan
from furniplan.sequence.orientation import pose_name
from furniplan.sequence.plan import DisassemblyPlan
from furniplan.sequence.planner import Exclusions
from furniplan.two_arm.orchestrator import (
    ArmRequest,
    OrderSearch,
    continue_orders,
    plan_orders,
    sequence_for,
)
from furniplan.two_arm.outcome import Failure, Status, failure_of

ORDERS_PER_TURN = 3  # failed orders in a pose before the next pose's turn


@phase_clock.timed("arms")
def plan_poses(
    request: ArmRequest, sequence: DisassemblyPlan, termination: Termination
) -> Plan | Failure:
    """Both arms' motions, in ``sequence``'s resting pose and, with
    ``orientation="auto"`` and no staging given, in the next ones that have a
    disassembly, in turns (see module). Each pose has ``termination``'s work budget
    of its own, so a pose whose search is long does not take the others'."""
    if request.config.orientation != "auto" or request.staging is not None:
        return plan_orders(request, sequence, termination)
    failed: list[tuple[NDArray[np.float64], str]] = []
    waiting: list[OrderSearch] = []  # poses that had their turn, to go on with
    no_new_pose: Failure | None = None  # the sequence planner's answer once it has none
    budget = False  # some pose failed only for a sampling budget: not a proof
    search = _pose(sequence, termination)
    while True:
        others = bool(waiting) or no_new_pose is None
        out = _go_on(request, search, ORDERS_PER_TURN if others else None, termination)
        if isinstance(out, Plan):
            return out
        if out is None:
            waiting.append(search)
        elif out.status is Status.TIMEOUT:
            if not failed:
                return out
            text = f"{out.text}; before that, {_poses_text(failed)}"
            return Failure(Status.TIMEOUT, text, "", phase=out.phase)
        else:
            budget |= out.status is Status.BUDGET
            failed.append((search.sequence.T_world_assembly, out.summary))
        # Poses left untried when time runs out: not proven, exit 3.
        if termination.passed():
            return failure_of(termination.timeout(_poses_text(failed)))
        if no_new_pose is None:
            seen = [T for T, _ in failed] + [s.sequence.T_world_assembly for s in waiting]
            seq = sequence_for(request, Exclusions(skip_poses=tuple(seen)), termination)
            if not isinstance(seq, Failure):
                search = _pose(seq, termination)
                continue
            no_new_pose = seq
        if not waiting:
            return _no_other_pose(no_new_pose, _poses_text(failed), budget, termination)
        search = waiting.pop(0)


def _pose(sequence: DisassemblyPlan, termination: Termination) -> OrderSearch:
    """The search of ``sequence``'s pose, with a work meter of its own."""
    return OrderSearch(sequence, replace(termination, spent=WorkMeter()))


def _go_on(
    request: ArmRequest, search: OrderSearch, max_failed: int | None, termination: Termination
) -> Plan | Failure | None:
    """``continue_orders``, the work of the pose's own meter added to ``termination``'s
    (the caller sees it all)."""
    before = search.termination.spent.checks
    out = continue_orders(request, search, max_failed)
    termination.spent.checks += search.termination.spent.checks - before
    return out


def _no_other_pose(seq: Failure, poses: str, budget: bool, termination: Termination) -> Failure:
    """The answer when the sequence planner finds no other resting pose (``seq``)
    after the arms failed in ``poses``."""
    if seq.status is Status.BUDGET:
        # The other poses' removals were cut by a sampling budget: not proven either.
        text = f"{poses}; {seq.text}"
        return Failure(Status.BUDGET, text, text, phase=seq.phase)
    if seq.status is Status.TIMEOUT:
        return failure_of(termination.timeout(poses))
    text = f"{poses}; {seq.text}"
    if budget:
        return Failure(
            Status.BUDGET,
            f"{text}; not proven impossible: a sampling budget ended a search (a "
            "joint-space or removal search, or the parallel-jaw grasps tried)",
            text,
            phase="planning both arms",
        )
    return Failure(Status.IMPOSSIBLE, text, text)


def _poses_text(failed: list[tuple[NDArray[np.float64], str]]) -> str:
    return "; ".join(f"{pose_name(T)}: {reason}" for T, reason in failed)
