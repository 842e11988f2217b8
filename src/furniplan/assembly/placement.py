"""One placement (paper's Alg. 4 for one part): the assemble arm picks the staged
part and brings it home along its finishing path while the other arm holds.

Placing arm P: (release and retract, if it still holds a part) → transit
(joint path) → approach (straight along the tool axis) → suction on → lift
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
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.assembly.context import (
    CONTACT_ZONE_M,
    SUCTION_S,
    ArmState,
    PlanContext,
)
from furniplan.assembly.failures import PlacementFailed
from furniplan.assembly.letting_go import go_home, regrasp_held, release
from furniplan.assembly.next_arm import NextArm, in_the_way, room
from furniplan.assembly.placement_options import (
    IK_BRANCHES,
    Lazy,
    insert_options,
    leaving_room,
    pick_options,
    pre_insert,
)
from furniplan.assembly.regrasp import (
    blocks,
    next_part_sweep,
)
from furniplan.assembly.scene import ArmScene
from furniplan.assembly.timeline import Timeline
from furniplan.geometry.poses import invert
from furniplan.plan import Event, Segment
from furniplan.robot.grasp import Grasp

_MAX_CARRY_TRIES = 4
_PICKS_PER_INSERT = 2


@dataclass(frozen=True, eq=False)
class PlacementResult:
    """What one placement adds to the plan, and the arms afterwards."""

    segments: tuple[Segment, ...]
    events: tuple[Event, ...]
    states: dict[str, ArmState]
    start_s: float
    end_s: float
    hold_arm: str | None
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
    arm where it stands (``insert_alone``: without it; ``*_coarse``: clearances grown
    for the joint searches' first pass)."""

    insert: ArmScene
    insert_alone: ArmScene
    approach: ArmScene
    lift: ArmScene
    carry: ArmScene
    transit: ArmScene
    carry_coarse: ArmScene
    transit_coarse: ArmScene

    @classmethod
    def build(
        cls,
        ctx: PlanContext,
        arm: str,
        q_other: NDArray[np.float64],
        everything: Mapping[str, NDArray[np.float64]],
        part: str,
        T_tcp_part: NDArray[np.float64],
    ) -> _Scenes:
        """The tests for placing ``part`` (held at ``T_tcp_part``) among ``everything``
        (placed and staged parts, ``part`` among them)."""
        rest = {n: T for n, T in everything.items() if n != part}
        held = (part, T_tcp_part)
        return cls(
            insert=ctx.scene(arm, q_other, rest, phase="insert", carried=held),
            insert_alone=ctx.scene(arm, None, rest, phase="insert", carried=held),
            approach=ctx.scene(arm, q_other, everything, phase="approach", touching=(part,)),
            lift=ctx.scene(arm, q_other, rest, phase="lift", carried=held, carried_free=True),
            carry=ctx.scene(arm, q_other, rest, phase="carry", carried=held, carried_free=True),
            transit=ctx.scene(arm, q_other, everything, phase="transit"),
            carry_coarse=ctx.scene(
                arm, q_other, rest, phase="carry", carried=held, carried_free=True, coarse=True
            ),
            transit_coarse=ctx.scene(arm, q_other, everything, phase="transit", coarse=True),
        )


def place_part(
    ctx: PlanContext,
    index: int,
    part: str,
    arm: str,
    grasp: Grasp,
    T_world_staged: NDArray[np.float64],
    states: Mapping[str, ArmState],
    placed: Mapping[str, NDArray[np.float64]],
    staged: Mapping[str, NDArray[np.float64]],
    t0: float,
    last: bool,
    next_part: str | None = None,
    regrasp: bool = False,
    next_arm: NextArm | None = None,
) -> PlacementResult:
    """Plan placing ``part`` (step ``index``) by ``arm``; raises ``PlacementFailed``.

    states: both arms at the step's start. placed: parts home (name → final
    pose); staged: parts waiting (name → staged pose), ``part`` among them.
    next_part: the part placed next; when the holding arm touches its way, stands
    where ``next_arm`` (the other arm's ways of bringing it home) passes, or
    ``regrasp`` is set, the arm moves its grip to a placed part out of the way if
    it can (else it keeps holding ``part``). Of the IK branches that insert the
    part, those leaving ``next_arm`` a way are tried first.
    """
    other = ctx.other(arm)
    events: list[Event] = []
    line_p, line_o = Timeline(ctx, arm, t0), Timeline(ctx, other, t0)
    everything = {**placed, **staged}
    s_p, s_o = _clear_the_way(ctx, line_p, line_o, events, states, grasp, everything)
    T_tcp_part = invert(grasp.T_part_tcp)
    scenes = _Scenes.build(ctx, arm, s_o.q, everything, part, T_tcp_part)
    found = _candidate(ctx, arm, part, grasp, T_world_staged, T_tcp_part, s_p.q, scenes, placed,
                       None if last else next_arm)  # fmt: skip
    extra = ctx.part_reach_m(part, T_tcp_part)
    _bring_home(line_p, events, part, found, scenes, extra)
    q_hold = found.insert[-1]
    now_placed = {**placed, part: ctx.plan.finishing_path(part)[-1]}
    now_staged = {n: T for n, T in staged.items() if n != part}
    after = {**now_placed, **now_staged}

    hold_arm = other if s_o.holding is not None else None
    if s_o.holding is not None:
        line_o.still("hold", s_o.q, s_o.holding[0], line_p.t)
        s_o = release(ctx, line_o, events, s_o, q_hold, after)
    s_p = ArmState(q_hold, (part, T_tcp_part), grasp.width_m)
    line_p.still("hold", q_hold, part, line_o.t)
    regrasped = regrasp_failed = False
    if (
        next_part is not None
        and not last
        and (
            regrasp
            or blocks(ctx, arm, q_hold, next_part_sweep(ctx, next_part))
            or (next_arm is not None and in_the_way(room(ctx, arm, q_hold, next_arm), next_arm))
        )
    ):
        s_p, regrasped = regrasp_held(ctx, line_p, events, s_p, s_o.q, now_placed, after,
                                      next_part, next_arm)  # fmt: skip
        regrasp_failed = not regrasped
    if last:
        s_p = release(ctx, line_p, events, s_p, s_o.q, after)
    segments = sorted(line_p.segments + line_o.segments, key=lambda s: (s.start_s, s.arm))
    end = max(line_p.t, line_o.t)
    return PlacementResult(
        tuple(segments),
        tuple(sorted(events, key=lambda e: e.time_s)),
        {arm: s_p, other: s_o},
        t0,
        end,
        hold_arm,
        regrasped,
        regrasp_failed,
    )


def _clear_the_way(
    ctx: PlanContext,
    line_p: Timeline,
    line_o: Timeline,
    events: list[Event],
    states: Mapping[str, ArmState],
    grasp: Grasp,
    everything: Mapping[str, NDArray[np.float64]],
) -> tuple[ArmState, ArmState]:
    """Before the placing arm moves: it lets go of the part it still holds, and an
    idle other arm goes home. Both arms' states then (placing, other)."""
    arm, other, t0 = line_p.arm, line_o.arm, line_p.t
    s_p, s_o = states[arm], states[other]
    # Each arm's fingers as they are: the other's on the part it holds.
    ctx.set_grip(other, s_o.grip_m)
    ctx.set_grip(arm, s_p.grip_m)
    if s_p.holding is not None:
        s_p = release(ctx, line_p, events, s_p, s_o.q, everything)
    ctx.set_grip(arm, grasp.width_m)
    if s_o.holding is None:
        line_o.wait(line_p.t - t0)
        s_o = go_home(ctx, line_o, s_o, s_p.q, everything)
        line_p.wait(line_o.t - line_p.t)
    return s_p, s_o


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
    ctx: PlanContext,
    arm: str,
    part: str,
    grasp: Grasp,
    T_world_staged: NDArray[np.float64],
    T_tcp_part: NDArray[np.float64],
    q_start: NDArray[np.float64],
    scenes: _Scenes,
    placed: Mapping[str, NDArray[np.float64]],
    next_arm: NextArm | None,
) -> _Candidate:
    """The first way to place the part that works: insert options (those leaving
    ``next_arm`` a way first), each with its lines in and the pick options, joined by
    a carry and a transit; ``PlacementFailed`` saying why when none does."""
    T_grasp = T_world_staged @ grasp.T_part_tcp
    reasons: list[str] = []
    extra = ctx.part_reach_m(part, T_tcp_part)
    by_other = [False]
    tcp_path = ctx.plan.finishing_path(part) @ grasp.T_part_tcp
    inserts = Lazy(insert_options(ctx, arm, part, T_tcp_part, tcp_path, scenes.insert,
                                  q_start, reasons, scenes.insert_alone, by_other),
                   ctx, "insert")  # fmt: skip
    picks = Lazy(pick_options(ctx, arm, part, T_grasp, T_tcp_part, scenes.approach, scenes.lift,
                              q_start, reasons), ctx, "pick")  # fmt: skip
    top_z = _top_z(ctx, placed)
    entries: dict[int, list[NDArray[np.float64]] | None] = {}
    transits: dict[int, NDArray[np.float64] | None] = {}
    motions: list[str] = []  # why the joint motions to an insert failed
    tries = 0
    budget = False  # a joint search ran out of checks: the failure is not proven
    no_pick = IK_BRANCHES  # the first pick index with no pick option
    for j, i in _carry_pairs(leaving_room(ctx, arm, inserts, next_arm)):
        if tries >= _MAX_CARRY_TRIES:
            break
        insert = inserts.get(j)
        if j not in entries:
            with ctx.stats.timed("carry"):
                entries[j] = pre_insert(ctx, arm, insert, scenes.carry, extra, part,
                                        T_tcp_part, top_z)  # fmt: skip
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
        with ctx.stats.timed("carry"):
            key = ("carry", part, arm, str(i), str(j))
            carry = ctx.joint_path(
                scenes.carry, scenes.carry_coarse, arm, pick[1][-1], entry[0][0], key, extra
            )
        if not carry.found:
            motions.append(f"carry: no joint path found ({carry.status})")
            budget = True
            continue
        if i not in transits:
            with ctx.stats.timed("transit"):
                tkey = ("transit", part, arm, str(i))
                tr = ctx.joint_path(scenes.transit, scenes.transit_coarse, arm, q_start,
                                    pick[0][0], tkey)  # fmt: skip
            transits[i] = tr.q
            if tr.q is None:
                motions.append(f"transit: no joint path found ({tr.status})")
                budget = True
        transit = transits[i]
        if transit is None:
            continue
        assert carry.q is not None
        return _Candidate(transit, pick[0], pick[1], carry.q, tuple(entry), insert)
    raise _no_candidate(inserts, picks, reasons, motions, budget, by_other[0])


def _no_candidate(
    inserts: Lazy,
    picks: Lazy,
    reasons: list[str],
    motions: list[str],
    budget: bool,
    by_other: bool,
) -> PlacementFailed:
    """Why no way to place the part worked: no insert, no pick, or (both found) no
    joint motion joining them; ``budget``: a joint search ran out of checks."""
    if inserts.get(0) is None:
        return PlacementFailed(
            "no IK branch follows the finishing path: " + "; ".join(reasons[:3]),
            other_arm=by_other,
        )
    if picks.get(0) is None:
        return PlacementFailed("the staged part cannot be picked: " + "; ".join(reasons[-3:]))
    # Inserts were found: what failed is getting the part to one of them.
    return PlacementFailed("; ".join(dict.fromkeys(motions[-3:] or reasons[-3:])), budget)


def _top_z(ctx: PlanContext, placed: Mapping[str, NDArray[np.float64]]) -> float:
    """The height of the top of the parts placed (0 for none)."""
    return max(
        (
            float((ctx.shapes[n].hull @ T[:3, :3].T)[:, 2].max() + T[2, 3])
            for n, T in placed.items()
        ),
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
    line.move("transit", c.transit, None, straight=False, scene=scenes.transit)
    line.move("approach", c.approach, None, straight=True, slow_m=(0.0, CONTACT_ZONE_M))
    events.append(Event(line.t, arm, "suction_on", part))
    line.wait(SUCTION_S)
    line.move("lift", c.lift, part, straight=True, slow_m=(CONTACT_ZONE_M, 0.0))
    line.move("carry", c.carry, part, straight=False, scene=scenes.carry, extra_radius_m=extra)
    # The lines into the finishing path's start come slowly over its last stretch.
    for k, piece in enumerate(c.entry):
        end = CONTACT_ZONE_M if k == len(c.entry) - 1 else 0.0
        line.move("carry", piece, part, straight=True, slow_m=(0.0, end))
    line.move("insert", c.insert, part, straight=True)
    events.append(Event(line.t, arm, "hold", part))
