"""How a step's assembly is held while the next part comes home: by the other arm
gripping a placed part, or by no arm, only when the parts placed stay put without one
(and for the first part, when there is nothing to hold).

Whether they stay put is the quasi-static test of ``steadiness.py``: unfastened parts,
under gravity and the insertion's push, the held part fixed. Most furniture stands only
once fastened (a shelf butted between two sides falls without its screws): a held step
whose parts would move unfastened is kept, and says so in ``fasten``. It then relies on
the paper's assumption that each part is fastened once home (by a third arm or a
person, between the steps); the grip on the fastened sub-assembly holds all of it.
Holds with which the parts stay put unfastened are preferred (``regrasp.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

from furniplan.two_arm.arm_state import ArmState
from furniplan.two_arm.caches import PlanCaches
from furniplan.two_arm.failures import PlacementFailed
from furniplan.two_arm.problem import Problem
from furniplan.two_arm.steadiness import steady
from furniplan.two_arm.step_input import StepInput

FIRST_PART = "the first part: nothing is placed to hold"


@dataclass(frozen=True)
class StepHold:
    """How one step is held: by ``arm`` gripping placed part ``part``; or unheld
    (``arm`` None) with ``reason``: the first part, or why the parts placed stay put
    without a holder. ``fasten``: when held, why the step relies on the placed parts'
    joints being fastened (what would move unfastened); "" when they stay put as they
    are."""

    arm: str | None
    part: str | None = None
    reason: str = ""
    fasten: str = ""


def step_hold(
    problem: Problem, caches: PlanCaches, step: StepInput, other: ArmState, why_none: str
) -> StepHold:
    """How ``step`` is held, the other arm's state ``other`` once it has taken what hold
    it could (``why_none``: why it found none). Raises ``PlacementFailed`` when it holds
    nothing and the parts placed do not stay put without a holder: not a proof, as the
    holds tried are a sample (``budget``)."""
    if not step.placed:
        return StepHold(None, reason=FIRST_PART)
    arm = problem.other(step.arm)
    if other.holding is not None:
        held = other.holding[0]
        verdict = steady(problem, caches, step.placed, held, step.part)
        fasten = "" if verdict.stays else f"unfastened, {verdict.reason}"
        return StepHold(arm, held, fasten=fasten)
    verdict = steady(problem, caches, step.placed, None, step.part)
    if not verdict.stays:
        raise PlacementFailed(
            f"arm {arm} finds no hold on the parts placed ({why_none}) and they do not "
            f"stay put without one as {step.part!r} comes home: {verdict.reason}",
            budget=True,
        )
    push = problem.config.insert_push_n
    return StepHold(
        None,
        reason=(
            f"the parts placed stay put without a holder under gravity and the {push:g} N "
            f"push of {step.part!r} (quasi-static check); arm {arm} found no hold: {why_none}"
        ),
    )
