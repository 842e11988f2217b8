"""What a planner returns when it finds nothing, as a typed value (OMPL's
``PlannerStatus``): proven impossible with its cause, cut by a sampling budget, or out
of time. The orchestrator decides from these statuses alone; ``error_of`` is the
one place a status becomes the error the user sees (exit 2 for a proof, 3 for the
rest)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Literal

from furniplan.deadline import Termination
from furniplan.errors import BudgetExhausted, FurniplanError, NoPlanPossible, PlanningTimeout


class Status(Enum):
    """How a planner ended without a plan."""

    IMPOSSIBLE = "impossible"  # proven, under the current rules and motions
    BUDGET = "budget"  # a sampled search ran out of its budget: not proven
    TIMEOUT = "timeout"  # the deadline passed: not proven


Reach = Literal["order", "pose"]
"""How far a failure of the arms reaches: "order", another assembly order may do;
"pose", no order in this resting pose can (a part out of reach, or held by no arm
whatever the order)."""


@dataclass(frozen=True)
class Failure:
    """No plan from a planner, and why.

    text: the whole message. summary: the one-line cause (for a proof its reason;
        otherwise what was tried), as other messages quote it. details: per-part
        explanations of a proof. part: the part it is about, if one. phase: the work
        under way when a budget or the deadline ended it. step: the step of the
        order that failed (-1: none). reach: see ``Reach``.
    """

    status: Status
    text: str
    summary: str
    details: tuple[str, ...] = ()
    part: str | None = None
    phase: str = ""
    step: int = -1
    reach: Reach = "order"


def failure_of(err: FurniplanError, reach: Reach = "pose") -> Failure:
    """The ``Failure`` of an error raised inside a planner (``NoPlanPossible``,
    ``BudgetExhausted`` or ``PlanningTimeout``); other errors are not failures."""
    if isinstance(err, NoPlanPossible):
        return Failure(Status.IMPOSSIBLE, str(err), err.reason, err.details, err.part, reach=reach)
    if isinstance(err, PlanningTimeout):
        status = Status.BUDGET if isinstance(err, BudgetExhausted) else Status.TIMEOUT
        return Failure(status, str(err), err.tried, part=err.part, phase=err.phase, reach=reach)
    raise err


def error_of(failure: Failure) -> FurniplanError:
    """The error a failure is reported as: ``NoPlanPossible`` (exit 2) only for a
    proof; ``BudgetExhausted`` or ``PlanningTimeout`` (exit 3) otherwise."""
    f = failure
    if f.status is Status.IMPOSSIBLE:
        return NoPlanPossible(f.summary, f.details, part=f.part)
    if f.status is Status.BUDGET:
        return BudgetExhausted(f.text, f.phase, f.summary, part=f.part)
    return PlanningTimeout(f.text, f.phase, f.summary, part=f.part)


def refusal(reason: str, budget: bool, step: int = -1, reach: Reach = "order") -> Failure:
    """ "No Plan Possible" for ``reason`` when every failure was proven; else (some
    search ended by a sampling budget) no plan found, not proven."""
    if not budget:
        return Failure(Status.IMPOSSIBLE, reason, reason, step=step, reach=reach)
    text = (
        f"{reason}; not proven impossible: a sampling budget ended it (a joint-space "
        "search's checks, the jaw grasps sampled, or a grasp passed over as blocked by "
        "where the holding arm stood in an earlier attempt)"
    )
    return Failure(Status.BUDGET, text, reason, phase="planning both arms", step=step, reach=reach)


def out_of_work(termination: Termination, tried: str) -> Failure:
    """The failure of a search whose work budget ran out, after ``tried``."""
    text = (
        f"no plan found within the work budget of {termination.budget_checks} validity "
        f"checks; tried: {tried}; not proven impossible"
    )
    return Failure(Status.BUDGET, text, tried, phase="planning both arms", reach="pose")
