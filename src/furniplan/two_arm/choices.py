"""The choices varied between attempts: the arm placing each step, the grasp rank
per part, steps swapped to the other arm, which arm starts, and regrasps asked of
the holding arm; ``next_choice`` changes them after a failed step."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field

from furniplan.geometry.poses import invert
from furniplan.grasps.grasp import Grasp
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.caches import PlanCaches
from furniplan.two_arm.failures import StepFailed
from furniplan.two_arm.grasp_choice import GraspChoice
from furniplan.two_arm.next_arm import NextArm, blocked_by, next_arm_paths, room
from furniplan.two_arm.regrasp import blocks, next_part_sweep
from furniplan.two_arm.scene import Held, Layout

_LOG = logging.getLogger(__name__)


@dataclass
class Choices:
    """What the current attempt uses: an arm per step, a grasp rank per part."""

    arms: dict[int, str] = field(default_factory=dict)
    grasp_rank: dict[str, int] = field(default_factory=dict)
    swapped: set[int] = field(default_factory=set)
    # The arm placing the first step (an index into the arm names), chosen before the
    # first attempt by looking ahead at the second step; ``flipped`` starts with the other.
    first: int = 0
    flipped: bool = False  # the first step's arm is the other one than ``first``
    # Steps after which the holding arm must regrasp; and those where it did.
    regrasp: set[int] = field(default_factory=set)
    regrasped: set[int] = field(default_factory=set)
    # Steps whose holding arm tried to regrasp and found no grip: asking again is futile.
    regrasp_failed: set[int] = field(default_factory=set)
    # Whether a grasp was passed over unplanned (judged by the holder's pose in an
    # earlier attempt): a refusal after that is not proven.
    passed_over: bool = False


def arms_for(order: tuple[str, ...], choices: Choices, names: tuple[str, ...]) -> list[str]:
    """The placing arm of every step: alternate (from the ``first`` arm, or the other
    when flipped), except where a step was swapped."""
    out: list[str] = []
    for i in range(len(order)):
        if i in choices.arms:
            out.append(choices.arms[i])
        elif not out:
            out.append(names[(choices.first + choices.flipped) % 2])
        else:
            out.append(names[1] if out[-1] == names[0] else names[0])
    return out


def _hold_leaves_way(
    motion: ArmMotion, part: str, arm: str, grasps: Sequence[Grasp], nxt: NextArm
) -> bool:
    """Whether ``arm`` holds ``part`` home with one of ``grasps`` on some IK branch free
    of the floor, itself and the parts placed before, clear of the next part's sweep
    and leaving the next arm a way (a path of ``nxt``). Sampled as ``room`` is: a
    preference, not a proof."""
    problem = motion.problem
    order = problem.order
    before = {n: problem.final_pose(n) for n in order[: order.index(part)]}
    T_final = problem.final_pose(part)
    sweep = next_part_sweep(problem, nxt.part)
    prev = motion.grips[arm]
    try:
        for g in grasps:
            motion.set_grip(arm, g.width_m)
            layout = Layout(None, before, held=Held(part, invert(g.T_part_tcp)))
            scene = motion.scene(arm, layout, "next_arm")
            for sol in problem.kin[arm].ik(T_final @ g.T_part_tcp):
                if scene.first_invalid(sol.q[None, :]) >= 0 or blocks(motion, arm, sol.q, sweep):
                    continue
                if not nxt.paths or room(motion, arm, sol.q, nxt)[1] > 0:
                    return True
    finally:
        motion.set_grip(arm, prev)
    return False


def first_arm(motion: ArmMotion, caches: PlanCaches, grasps: GraspChoice) -> int:
    """The arm to start with (an index into the arm names): the first, unless every way
    it holds the first part stands in all of the second part's ways home for the
    other arm while the second arm leaves the first arm a way (so a restart would
    start with the second arm after the first step's holder blocked the next)."""
    order = motion.problem.order
    names = motion.problem.workcell.arm_names
    if len(order) < 2:
        return 0

    def leaves_room(k: int) -> bool:
        arm, nxt_arm = names[k], names[1 - k]
        nxt = next_arm_paths(motion, caches, order[1], nxt_arm, grasps.usable(order[1], nxt_arm))
        return _hold_leaves_way(motion, order[0], arm, grasps.usable(order[0], arm), nxt)

    if leaves_room(0) or not leaves_room(1):
        return 0
    _LOG.debug("arm %s starts: arm %s holding %r blocks the next part", names[1], names[0],
               order[0])  # fmt: skip
    return 1


def next_choice(
    motion: ArmMotion, caches: PlanCaches, grasps: GraspChoice, choices: Choices, f: StepFailed
) -> bool:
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
        while rank < len(usable) and blocked_by(motion, caches, f.holder, f.part, f.arm,
                                                usable[rank]):  # fmt: skip
            _LOG.debug("grasp %d of %r passed over: the holding arm blocks it", rank, f.part)
            choices.passed_over = True
            rank += 1
    if rank < len(usable):
        choices.grasp_rank[f.part] = rank
        return True
    # Early in the order, start with the other arm: the alternation stays whole.
    n = len(motion.problem.order)
    if not choices.flipped and not choices.swapped and 0 < f.index < max(2, n // 2):
        choices.flipped = True
        choices.arms.clear()
        choices.grasp_rank.clear()
        choices.regrasp.clear()
        return True
    if f.index in choices.swapped:
        return False
    choices.swapped.add(f.index)
    choices.arms[f.index] = motion.problem.other(f.arm)
    choices.grasp_rank[f.part] = 0
    # Later steps keep alternating from the swapped one.
    for k in [k for k in choices.arms if k > f.index]:
        del choices.arms[k]
    if f.holder is not None and f.other_arm:
        _keep_placing(motion, caches, grasps, choices, f.index)
    return True


def _keep_placing(
    motion: ArmMotion, caches: PlanCaches, grasps: GraspChoice, choices: Choices, index: int
) -> None:
    """After step ``index`` went to the arm that held the part before it (that hold stood
    in the other arm's way): each later step whose previous part, however its arm
    holds it (``_hold_leaves_way``), leaves the alternating arm no way home goes to
    that same arm too, as the restart its failure would cause would have it (not
    marked swapped: when it fails, the alternating arm is tried)."""
    order = motion.problem.order
    names = motion.problem.workcell.arm_names
    for j in range(index + 1, len(order)):
        prev_arm = arms_for(order, choices, names)[j - 1]
        alt = motion.problem.other(prev_arm)
        if not grasps.usable(order[j], prev_arm):
            continue
        nxt = next_arm_paths(motion, caches, order[j], alt, grasps.usable(order[j], alt))
        held = grasps.usable(order[j - 1], prev_arm)
        if not _hold_leaves_way(motion, order[j - 1], prev_arm, held, nxt):
            _LOG.debug("step %d to arm %s: its hold of %r blocks arm %s", j + 1, prev_arm,
                       order[j - 1], alt)  # fmt: skip
            choices.arms[j] = prev_arm
            choices.grasp_rank.pop(order[j], None)
