"""One placement (paper's Alg. 4 for one part): the assemble arm picks the staged
part and brings it home along its finishing path while the other arm holds.

Placing arm P: (release and retract, if it still holds a part) → transit
(joint path) → approach (straight along the tool axis) → grip → lift
(straight up) → carry (joint path, part attached) → insert (the finishing
path, by IK on one branch) → hold. The other arm O holds still meanwhile,
then releases its part and retracts along its tool axis; an O holding nothing
goes home first, out of P's way. The last placement also releases and retracts P.

Choices tried, in order: every IK branch that follows the finishing path (those
whose end leaves the next arm a way in first: ``next_arm.py``), every IK branch
that approaches and lifts the part, nearest pairs first (``placement_options.py``);
the carries tried are spread over the inserts, two picks each first, so one insert
start that is hard to reach does not use them all up.
The arms' motions are laid out in time by ``timeline.py``; releasing, going home
and regrasping are in ``letting_go.py``.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.geometry.poses import invert
from furniplan.plan import Event, Segment
from furniplan.two_arm.arm_motion import ArmMotion, Scenes
from furniplan.two_arm.arm_state import ArmState
from furniplan.two_arm.caches import PlanCaches
from furniplan.two_arm.cup_hold import carry_slips
from furniplan.two_arm.failures import PlacementFailed
from furniplan.two_arm.holding import StepHold, step_hold
from furniplan.two_arm.letting_go import go_home, regrasp_held, release, take_hold
from furniplan.two_arm.next_arm import in_the_way, room
from furniplan.two_arm.placement_options import (
    IK_BRANCHES,
    InsertScenes,
    Lazy,
    Why,
    insert_options,
    leaving_room,
    pick_options,
    pre_insert,
    turned_near,
)
from furniplan.two_arm.regrasp import RegraspRequest, blocks, next_part_sweep
from furniplan.two_arm.scene import ArmScene, Held, Layout
from furniplan.two_arm.steadiness import steady
from furniplan.two_arm.step_input import StepInput
from furniplan.two_arm.timeline import Timeline
from furniplan.two_arm.tool_changes import visit_dock
from furniplan.two_arm.tool_moves import CONTACT_ZONE_M, SUCTION_S

_MAX_CARRY_TRIES = 4
_PICKS_PER_INSERT = 2


@dataclass(frozen=True, eq=False)
class PlacementResult:
    """What one placement adds to the plan, and the arms afterwards."""

    segments: tuple[Segment, ...]
    events: tuple[Event, ...]
    states: dict[str, ArmState]
    span_s: tuple[float, float]  # when the step starts and ends
    hold: StepHold
    regrasped: bool = False
    regrasp_failed: bool = False  # it tried to move its grip out of the way and could not


@dataclass(frozen=True, eq=False)
class _Candidate:
    """One way to place the part: the placing arm's joint paths (k, 6), in the order
    they run."""

    transit: NDArray[np.float64]  # from where the arm stands to the pre-grasp
    approach: NDArray[np.float64]  # straight along the tool axis to the grasp
    lift: NDArray[np.float64]  # straight up with the part
    carry: NDArray[np.float64]  # joint path to the lines into the finishing path
    entry: tuple[NDArray[np.float64], ...]  # straight lines into its start
    insert: NDArray[np.float64]  # along the finishing path, to the hold


@dataclass(frozen=True, eq=False)
class _Scenes:
    """The placing arm's validity tests in one placement, built once, with the other
    arm where it stands (the carry and transit with their coarse twins for the joint
    searches' first pass)."""

    insert: InsertScenes
    approach: ArmScene
    lift: ArmScene
    carry: Scenes
    transit: Scenes

    @classmethod
    def build(cls, motion: ArmMotion, step: StepInput, q_other: NDArray[np.float64]) -> _Scenes:
        """The tests for placing the step's part among the parts placed and staged."""
        everything = {**step.placed, **step.waiting}
        rest = {n: T for n, T in everything.items() if n != step.part}
        T_tcp_part = invert(step.grasp.T_part_tcp)
        held, carried = Held(step.part, T_tcp_part), Held(step.part, T_tcp_part, free=True)
        arm = step.arm
        return cls(
            insert=InsertScenes(
                motion.scene(arm, Layout(q_other, rest, held=held), "insert"),
                motion.scene(arm, Layout(None, rest, held=held), "insert"),
            ),
            approach=motion.scene(arm, Layout(q_other, everything, (step.part,)), "approach"),
            lift=motion.scene(arm, Layout(q_other, rest, held=carried), "lift"),
            carry=motion.scenes(arm, Layout(q_other, rest, held=carried), "carry"),
            transit=motion.scenes(arm, Layout(q_other, everything), "transit"),
        )


@dataclass(eq=False)
class _Lines:
    """The two arms' timelines in one placement (placing, other) and its events."""

    placing: Timeline
    other: Timeline
    events: list[Event] = field(default_factory=list)


def place_part(
    motion: ArmMotion, caches: PlanCaches, step: StepInput
) -> PlacementResult | PlacementFailed:
    """Plan placing the step's part by its arm; the placement, or why it failed.

    After the first step the other arm holds the assembly meanwhile: it keeps the
    grip it has, or, holding nothing, first takes a hold on a placed part before the
    placing arm lets go of the part it holds (``holding.py``). A step goes unheld
    only when the parts placed stay put without a holder. When the placing arm,
    holding the part home, touches the next part's way, stands where
    ``step.next_arm`` (the other arm's ways of bringing it home) passes, grips it so
    that the next push would move the assembly, or ``step.regrasp`` is set, it moves
    its grip to a placed part out of the way if it can (else it keeps holding the
    part); the other arm lets go after that. Of the IK branches that insert the part,
    those leaving ``step.next_arm`` a way are tried first.
    """
    try:
        return _place(motion, caches, step)
    except PlacementFailed as err:
        return err


def _place(motion: ArmMotion, caches: PlanCaches, step: StepInput) -> PlacementResult:
    problem = motion.problem
    arm, part = step.arm, step.part
    other = problem.other(arm)
    placing = Timeline(motion, arm, step.t0, carried=(step.part, step.grasp))
    lines = _Lines(placing, Timeline(motion, other, step.t0))
    line_p, line_o, events = lines.placing, lines.other, lines.events
    still_held = step.states[arm].holding
    if step.change is not None and still_held is not None:
        # Its release would be planned with the new tool: a change waits for a free arm.
        raise PlacementFailed(
            f"arm {arm} would change its tool while it still holds {still_held[0]!r}: "
            "a change is made only by a free arm"
        )
    s_p, s_o, hold = _clear_the_way(motion, caches, lines, step)
    if step.change is not None:
        everything = {**step.placed, **step.waiting}
        s_p = visit_dock(motion, step.change, (line_p, events), (s_p, s_o), everything, part)
    T_tcp_part = invert(step.grasp.T_part_tcp)
    scenes = _Scenes.build(motion, step, s_o.q)
    found = _candidate(motion, step, s_p.q, scenes)
    _bring_home(line_p, events, part, found, scenes, problem.part_reach_m(part, T_tcp_part))
    q_hold = found.insert[-1]
    now_placed = {**step.placed, part: problem.final_pose(part)}
    after = {**now_placed, **{n: T for n, T in step.waiting.items() if n != part}}
    s_p = ArmState(q_hold, (part, T_tcp_part), step.grasp.width_m)
    regrasped = regrasp_failed = False
    why = _must_regrasp(motion, caches, step, q_hold)
    if why:
        assert step.next_part is not None
        # The other arm holds on while this one moves its grip: the assembly is held.
        if s_o.holding is not None:
            line_o.still("hold", s_o.q, s_o.holding[0], line_p.t)
        ask = RegraspRequest(arm, s_o.q, now_placed, after, step.next_part, step.next_arm,
                             steady_only=why == "unsteady")  # fmt: skip
        s_p, regrasped = regrasp_held(motion, caches, line_p, events, s_p, ask)
        regrasp_failed = not regrasped
    if s_o.holding is not None:
        line_o.still("hold", s_o.q, s_o.holding[0], line_p.t)
        s_o = release(motion, line_o, events, s_o, Layout(s_p.q, after))
    if s_p.holding is not None:
        line_p.still("hold", s_p.q, s_p.holding[0], line_o.t)
    if step.last:
        s_p = release(motion, line_p, events, s_p, Layout(s_o.q, after))
    segments = sorted(line_p.segments + line_o.segments, key=lambda s: (s.start_s, s.arm))
    return PlacementResult(
        tuple(segments),
        tuple(sorted(events, key=lambda e: e.time_s)),
        {arm: s_p, other: s_o},
        (step.t0, max(line_p.t, line_o.t)),
        hold,
        regrasped,
        regrasp_failed,
    )


def _must_regrasp(
    motion: ArmMotion, caches: PlanCaches, step: StepInput, q_hold: NDArray[np.float64]
) -> str:
    """Why the placing arm, holding its part home at ``q_hold``, must move its grip
    before the next step, or "": "asked", "in the way" (it touches the next part's way,
    or stands where the next arm passes), or "unsteady" (it holds for the other arm's
    next placement, and the parts would move unfastened under its push: a grip that
    keeps them still is sought)."""
    nxt, next_arm = step.next_part, step.next_arm
    if nxt is None:
        return ""
    problem = motion.problem
    if step.regrasp:
        return "asked"
    if blocks(motion, step.arm, q_hold, next_part_sweep(problem, nxt)):
        return "in the way"
    if next_arm is None:
        return ""
    if in_the_way(room(motion, step.arm, q_hold, next_arm), next_arm):
        return "in the way"
    placed = (*step.placed, step.part)
    if next_arm.arm != step.arm and not steady(problem, caches, placed, step.part, nxt).stays:
        return "unsteady"
    return ""


def _clear_the_way(
    motion: ArmMotion, caches: PlanCaches, lines: _Lines, step: StepInput
) -> tuple[ArmState, ArmState, StepHold]:
    """Before the placing arm moves: an other arm holding nothing takes a hold (or
    goes home out of the way when it finds none), then the placing arm lets go of the
    part it still holds. Both arms' states then (placing, other) and how the step
    is held."""
    line_p, line_o = lines.placing, lines.other
    arm, other = line_p.arm, line_o.arm
    everything = {**step.placed, **step.waiting}
    s_p, s_o = step.states[arm], step.states[other]
    # Each arm's fingers as they are: the other's on the part it holds.
    motion.set_grip(other, s_o.grip_m)
    motion.set_grip(arm, s_p.grip_m)
    why_none = ""
    if step.placed and s_o.holding is None:
        ask = RegraspRequest(other, s_p.q, step.placed, everything, step.part, step.ways)
        s_o, why_none = take_hold(motion, caches, line_o, lines.events, s_o, ask)
        # The placing arm stays still meanwhile, holding on to its part if it has one.
        if s_p.holding is not None:
            line_p.still("hold", s_p.q, s_p.holding[0], line_o.t)
        line_p.wait(line_o.t - line_p.t)
    hold = step_hold(motion.problem, caches, step, s_o, why_none)
    if s_p.holding is not None:
        s_p = release(motion, line_p, lines.events, s_p, Layout(s_o.q, everything))
    motion.set_grip(arm, step.grasp.width_m)
    if s_o.holding is None:
        line_o.wait(line_p.t - line_o.t)
        s_o = go_home(motion, line_o, s_o, Layout(s_p.q, everything))
        line_p.wait(line_o.t - line_p.t)
    return s_p, s_o, hold


def _carry_pairs(inserts: Iterator[int]) -> Iterator[tuple[int, int]]:
    """(insert, pick) option pairs in the order their carries are tried: the first
    ``_PICKS_PER_INSERT`` picks of each insert (in the order given), then the other
    picks. The carry tries are then spread over the inserts: when every carry to one
    insert's start runs out of checks, it is that goal (its IK branch, among the parts
    placed) that is hard to reach, and another branch's start often is not."""
    seen: list[int] = []
    for j in inserts:
        seen.append(j)
        for i in range(_PICKS_PER_INSERT):
            yield j, i
    for j in seen:
        for i in range(_PICKS_PER_INSERT, IK_BRANCHES):
            yield j, i


def _candidate(
    motion: ArmMotion, step: StepInput, q_start: NDArray[np.float64], scenes: _Scenes
) -> _Candidate:
    """The first way to place the part that works: insert options (those leaving
    the next arm a way first), each with its lines in and the pick options, joined by
    a carry and a transit; ``PlacementFailed`` saying why when none does."""
    problem, stats = motion.problem, motion.stats
    arm, part = step.arm, step.part
    why = Why()
    extra = problem.part_reach_m(part, invert(step.grasp.T_part_tcp))
    inserts = Lazy(insert_options(motion, step, scenes.insert, q_start, why), stats, "insert")
    picks = Lazy(pick_options(motion, step, (scenes.approach, scenes.lift), q_start, why),
                 stats, "pick")  # fmt: skip
    top_z = _top_z(problem.shapes, step.placed)
    entries: dict[int, list[NDArray[np.float64]] | None] = {}
    transits: dict[int, NDArray[np.float64] | None] = {}
    motions: list[str] = []  # why the joint motions to an insert failed
    tries = 0
    budget = False  # a joint search ran out of checks: the failure is not proven
    no_pick = IK_BRANCHES  # the first pick index with no pick option
    next_arm = None if step.last else step.next_arm
    for j, i in _carry_pairs(leaving_room(motion, arm, inserts, next_arm)):
        if tries >= _MAX_CARRY_TRIES:
            break
        insert = inserts.get(j)
        if j not in entries:
            with stats.timed("carry"):
                entries[j] = pre_insert(motion, step, insert, scenes.carry.fine, top_z)
            if entries[j] is None:
                motions.append("the part cannot back out along its finishing path")
        entry = entries[j]
        if entry is None or i >= no_pick:
            continue
        pick = picks.get(i)
        if pick is None:
            no_pick = i
            continue
        tries += 1
        deadline.check(f"carry {tries} of part {part!r} by arm {arm!r}")
        model = problem.workcell.model_of(arm)
        *entry, insert = turned_near(
            pick[1][-1], (*entry, insert), (model.lower_rad, model.upper_rad)
        )
        with stats.timed("carry"):
            key = ("carry", part, arm, str(i), str(j))
            carry = motion.joint_path(scenes.carry, pick[1][-1], entry[0][0], key, extra)
        if not carry.found:
            motions.append(f"carry: no joint path found ({carry.status})")
            budget = True
            continue
        assert carry.q is not None
        carried = (pick[1], carry.q, *entry, insert)
        if (slip := carry_slips(motion.problem, arm, part, step.grasp, carried)) is not None:
            motions.append(slip)
            continue
        if i not in transits:
            with stats.timed("transit"):
                tkey = ("transit", part, arm, str(i))
                tr = motion.joint_path(scenes.transit, q_start, pick[0][0], tkey)
            transits[i] = tr.q
            if tr.q is None:
                motions.append(f"transit: no joint path found ({tr.status})")
                budget = True
        transit = transits[i]
        if transit is None:
            continue
        return _Candidate(transit, pick[0], pick[1], carry.q, tuple(entry), insert)
    raise _no_candidate((inserts, picks), why, motions, budget)


def _no_candidate(
    options: tuple[Lazy, Lazy], why: Why, motions: list[str], budget: bool
) -> PlacementFailed:
    """Why no way to place the part worked: no insert, no pick, or (both found) no
    joint motion joining them; ``budget``: a joint search ran out of checks."""
    inserts, picks = options
    reasons = why.reasons
    if inserts.get(0) is None:
        return PlacementFailed(
            "no IK branch follows the finishing path: " + "; ".join(reasons[:3]),
            other_arm=why.by_other,
        )
    if picks.get(0) is None:
        return PlacementFailed("the staged part cannot be picked: " + "; ".join(reasons[-3:]))
    # Inserts were found: what failed is getting the part to one of them.
    return PlacementFailed("; ".join(dict.fromkeys(motions[-3:] or reasons[-3:])), budget)


def _top_z(shapes: Mapping, placed: Mapping[str, NDArray[np.float64]]) -> float:
    """The height of the top of the parts placed (0 for none)."""
    return max(
        (float((shapes[n].hull @ T[:3, :3].T)[:, 2].max() + T[2, 3]) for n, T in placed.items()),
        default=0.0,
    )


def _bring_home(
    line: Timeline,
    events: list[Event],
    part: str,
    c: _Candidate,
    scenes: _Scenes,
    extra: float,
) -> None:
    """The placing arm's motions of candidate ``c`` on its timeline, to the hold."""
    arm = line.arm
    line.path("transit", c.transit, None, scenes.transit.fine)
    line.line("approach", c.approach, None, slow_m=(0.0, CONTACT_ZONE_M))
    events.append(Event(line.t, arm, "grip", part))
    line.wait(SUCTION_S)
    line.line("lift", c.lift, part, slow_m=(CONTACT_ZONE_M, 0.0))
    line.path("carry", c.carry, part, scenes.carry.fine, extra)
    # The lines into the finishing path's start come slowly over its last stretch.
    for k, piece in enumerate(c.entry):
        end = CONTACT_ZONE_M if k == len(c.entry) - 1 else 0.0
        line.line("carry", piece, part, slow_m=(0.0, end))
    line.line("insert", c.insert, part)
    events.append(Event(line.t, arm, "hold", part))
