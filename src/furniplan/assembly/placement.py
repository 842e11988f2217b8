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
that approaches and lifts the part, nearest pairs first.
"""

from __future__ import annotations

from collections.abc import Mapping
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
from furniplan.assembly.timeline import Timeline
from furniplan.geometry.poses import invert
from furniplan.plan import Event, Grasp, Segment

_MAX_CARRY_TRIES = 4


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
    s_p, s_o = states[arm], states[other]
    events: list[Event] = []
    line_p, line_o = Timeline(ctx, arm, t0), Timeline(ctx, other, t0)
    everything = {**placed, **staged}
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

    T_tcp_part = invert(grasp.T_part_tcp)
    T_grasp = T_world_staged @ grasp.T_part_tcp
    rest = {n: T for n, T in everything.items() if n != part}
    held = (part, T_tcp_part)
    reasons: list[str] = []
    extra = ctx.part_reach_m(part, T_tcp_part)
    ins_scene = ctx.scene(arm, s_o.q, rest, phase="insert", carried=held)
    alone = ctx.scene(arm, None, rest, phase="insert", carried=held)
    by_other = [False]
    tcp_path = ctx.plan.finishing_path(part) @ grasp.T_part_tcp
    app_scene = ctx.scene(arm, s_o.q, everything, phase="approach", touching=(part,))
    lift_scene = ctx.scene(arm, s_o.q, rest, phase="lift", carried=held, carried_free=True)
    carry_scene = ctx.scene(arm, s_o.q, rest, phase="carry", carried=held, carried_free=True)
    transit_scene = ctx.scene(arm, s_o.q, everything, phase="transit")
    carry_coarse = ctx.scene(arm, s_o.q, rest, phase="carry", carried=held, carried_free=True,
                             coarse=True)  # fmt: skip
    transit_coarse = ctx.scene(arm, s_o.q, everything, phase="transit", coarse=True)
    inserts = Lazy(insert_options(ctx, arm, part, T_tcp_part, tcp_path, ins_scene, s_p.q,
                                    reasons, alone, by_other), ctx, "insert")  # fmt: skip
    picks = Lazy(pick_options(ctx, arm, part, T_grasp, T_tcp_part, app_scene, lift_scene,
                                s_p.q, reasons), ctx, "pick")  # fmt: skip
    top_z = max(
        (
            float((ctx.shapes[n].hull @ T[:3, :3].T)[:, 2].max() + T[2, 3])
            for n, T in placed.items()
        ),
        default=0.0,
    )
    entries: dict[int, list[NDArray[np.float64]] | None] = {}
    transits: dict[int, NDArray[np.float64] | None] = {}
    chosen = None
    motions: list[str] = []  # why the joint motions to an insert failed
    tries = 0
    budget = False  # a joint search ran out of checks: the failure is not proven
    for j in leaving_room(ctx, arm, inserts, next_arm if not last else None):
        insert = inserts.get(j)
        if j not in entries:
            with ctx.stats.timed("carry"):
                entries[j] = pre_insert(ctx, arm, insert, carry_scene, extra, part,
                                         T_tcp_part, top_z)  # fmt: skip
        entry = entries[j]
        if entry is None:
            motions.append("the part cannot back out along its finishing path")
            continue
        for i in range(IK_BRANCHES):
            pick = picks.get(i)
            if pick is None or tries >= _MAX_CARRY_TRIES:
                break
            tries += 1
            deadline.check(f"carry {tries} of part {part!r} by arm {arm!r}")
            with ctx.stats.timed("carry"):
                key = ("carry", part, arm, str(i), str(j))
                carry = ctx.joint_path(
                    carry_scene, carry_coarse, arm, pick[1][-1], entry[0][0], key, extra
                )
            if not carry.found:
                motions.append(f"carry: no joint path found ({carry.status})")
                budget = True
                continue
            if i not in transits:
                with ctx.stats.timed("transit"):
                    tkey = ("transit", part, arm, str(i))
                    tr = ctx.joint_path(transit_scene, transit_coarse, arm, s_p.q, pick[0][0], tkey)
                transits[i] = tr.q
                if tr.q is None:
                    motions.append(f"transit: no joint path found ({tr.status})")
                    budget = True
            transit = transits[i]
            if transit is None:
                continue
            assert carry.q is not None
            chosen = (transit, pick, carry.q, entry, insert)
            break
        if chosen is not None:
            break
    if chosen is None:
        if inserts.get(0) is None:
            raise PlacementFailed(
                "no IK branch follows the finishing path: " + "; ".join(reasons[:3]),
                other_arm=by_other[0],
            )
        if picks.get(0) is None:
            raise PlacementFailed("the staged part cannot be picked: " + "; ".join(reasons[-3:]))
        # Inserts were found: what failed is getting the part to one of them.
        raise PlacementFailed("; ".join(dict.fromkeys(motions[-3:] or reasons[-3:])), budget)
    transit_q, (approach_q, lift_q), carry_q, entry_q, insert_q = chosen

    line_p.move("transit", transit_q, None, straight=False, scene=transit_scene)
    line_p.move("approach", approach_q, None, straight=True, slow_m=(0.0, CONTACT_ZONE_M))
    events.append(Event(line_p.t, arm, "suction_on", part))
    line_p.wait(SUCTION_S)
    line_p.move("lift", lift_q, part, straight=True, slow_m=(CONTACT_ZONE_M, 0.0))
    line_p.move("carry", carry_q, part, straight=False, scene=carry_scene, extra_radius_m=extra)
    # The lines into the finishing path's start come slowly over its last stretch.
    for k, piece in enumerate(entry_q):
        end = CONTACT_ZONE_M if k == len(entry_q) - 1 else 0.0
        line_p.move("carry", piece, part, straight=True, slow_m=(0.0, end))
    line_p.move("insert", insert_q, part, straight=True)
    events.append(Event(line_p.t, arm, "hold", part))
    q_hold = insert_q[-1]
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
