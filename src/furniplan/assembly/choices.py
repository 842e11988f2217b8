"""The choices varied between attempts: the arm placing each step, the grasp rank
per part, steps swapped to the other arm, which arm starts, and regrasps asked of
the holding arm; ``next_choice`` changes them after a failed step."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

from furniplan.assembly.context import PlanContext
from furniplan.assembly.failures import StepFailed
from furniplan.assembly.grasp_choice import GraspChoice
from furniplan.assembly.next_arm import blocked_by

_LOG = logging.getLogger(__name__)


@dataclass
class Choices:
    """What the current attempt uses: an arm per step, a grasp rank per part."""

    arms: dict[int, str] = field(default_factory=dict)
    grasp_rank: dict[str, int] = field(default_factory=dict)
    swapped: set[int] = field(default_factory=set)
    flipped: bool = False  # the first step's arm is the second arm
    # Steps after which the holding arm must regrasp; and those where it did.
    regrasp: set[int] = field(default_factory=set)
    regrasped: set[int] = field(default_factory=set)
    # Steps whose holding arm tried to regrasp and found no grip: asking again is futile.
    regrasp_failed: set[int] = field(default_factory=set)
    # Whether a grasp was passed over unplanned (judged by the holder's pose in an
    # earlier attempt): a refusal after that is not proven.
    passed_over: bool = False


def arms_for(order: tuple[str, ...], choices: Choices, names: tuple[str, ...]) -> list[str]:
    """The placing arm of every step: alternate (from the first arm, or the second
    when flipped), except where a step was swapped."""
    out: list[str] = []
    for i in range(len(order)):
        if i in choices.arms:
            out.append(choices.arms[i])
        elif not out:
            out.append(names[1] if choices.flipped else names[0])
        else:
            out.append(names[1] if out[-1] == names[0] else names[0])
    return out


def next_choice(ctx: PlanContext, grasps: GraspChoice, choices: Choices, f: StepFailed) -> bool:
    """Have the previous holder regrasp (when it may be what is in the way), else change
    the failing step's grasp, else (early in the order, once) start with the other
    arm, else swap the step's arm; False when all are used up."""
    prev = f.index - 1
    tried = choices.regrasp | choices.regrasped | choices.regrasp_failed
    if prev >= 0 and f.other_arm and prev not in tried:
        choices.regrasp.add(prev)
        return True
    usable = grasps.usable(f.part, f.arm)
    rank = choices.grasp_rank.get(f.part, 0) + 1
    if f.holder is not None and f.other_arm:
        # Grasps whose every insert the holding arm surely blocks where it stands are
        # passed over: trying them would fail the same way.
        while rank < len(usable) and blocked_by(ctx, *f.holder, f.part, f.arm, usable[rank]):
            _LOG.debug("grasp %d of %r passed over: the holding arm blocks it", rank, f.part)
            choices.passed_over = True
            rank += 1
    if rank < len(usable):
        choices.grasp_rank[f.part] = rank
        return True
    # Early in the order, start with the other arm: the alternation stays whole.
    n = len(ctx.plan.assembly_order)
    if not choices.flipped and not choices.swapped and 0 < f.index < max(2, n // 2):
        choices.flipped = True
        choices.arms.clear()
        choices.grasp_rank.clear()
        choices.regrasp.clear()
        return True
    if f.index in choices.swapped:
        return False
    choices.swapped.add(f.index)
    choices.arms[f.index] = ctx.other(f.arm)
    choices.grasp_rank[f.part] = 0
    # Later steps keep alternating from the swapped one.
    for k in [k for k in choices.arms if k > f.index]:
        del choices.arms[k]
    return True
