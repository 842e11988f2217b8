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

import logging
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.assembly.cartesian import follow, line_poses
from furniplan.assembly.context import (
    CONTACT_ZONE_M,
    FREE_TOOL_SPEED_M_S,
    PRE_GRASP_M,
    RETRACT_M,
    SUCTION_S,
    TOOL_SPEED_M_S,
    ArmState,
    PlanContext,
)
from furniplan.assembly.next_arm import NextArm, in_the_way, room
from furniplan.assembly.regrasp import (
    blocks,
    held_state,
    hold_events,
    next_part_sweep,
    plan_regrasp,
)
from furniplan.assembly.scene import ArmScene
from furniplan.assembly.timing import time_optimal, time_path, time_tool_line, time_waypoints
from furniplan.geometry.poses import invert
from furniplan.motion.joint_path import bisection_order, path_states
from furniplan.plan import Event, Segment
from furniplan.robot.grasp import Grasp

_LOG = logging.getLogger(__name__)
_MAX_CARRY_TRIES = 4
PRE_INSERT_M = 0.08
DROP_CLEARANCE_M = 0.04


class StepFailure(Exception):
    """Placing one part failed; ``cause`` says why. ``budget``: some choice failed only
    because a joint-space search ran out of its budget (so the failure is not proven).
    ``other_arm``: the other (holding) arm may be what is in the way; False when every
    choice failed in the same way without it (so moving its grip cannot help)."""

    def __init__(self, cause: str, budget: bool = False, other_arm: bool = True) -> None:
        self.cause = cause
        self.budget = budget
        self.other_arm = other_arm
        super().__init__(cause)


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


class _Timeline:
    """Segments of one arm laid end to end in time."""

    def __init__(self, ctx: PlanContext, arm: str, t0: float) -> None:
        self.ctx, self.arm, self.t = ctx, arm, t0
        self.segments: list[Segment] = []

    def move(
        self,
        kind: str,
        q: NDArray[np.float64],
        part: str | None,
        *,
        straight: bool,
        scene: ArmScene | None = None,
        extra_radius_m: float = 0.0,
        slow_m: tuple[float, float] | None = None,
    ) -> None:
        """Add the joint path q (k, 6): a straight tool line, or a joint path, timed by
        TOPP-RA along a spline when ``scene`` certifies the spline's samples (else
        stopping at its corners). A straight line keeps the slow tool speed where it
        is near contact: all of it, or (``slow_m``) its first and last so many
        metres, and up to the free tool speed between. Timing never moves a
        straight line's waypoints."""
        model = self.ctx.model
        v, a = model.max_speed_rad_s, model.max_accel_rad_s2
        tcp = self.ctx.kin[self.arm].tcp(q)[:, :3, 3] if straight else None
        speed = TOOL_SPEED_M_S if straight else None
        timed = time_path(q, v, a, stop_at_corners=not straight, tcp=tcp, tcp_speed_m_s=speed)
        if self.ctx.config.timing == "toppra":
            better = None
            if straight:
                assert tcp is not None
                better = time_waypoints(q, v, a, tcp=tcp, tcp_speed_m_s=speed)
                if slow_m is not None:
                    fast = time_tool_line(q, v, a, tcp=tcp, slow=_near_contact(tcp, slow_m),
                                          slow_speed_m_s=TOOL_SPEED_M_S,
                                          free_speed_m_s=FREE_TOOL_SPEED_M_S)  # fmt: skip
                    if fast is not None and (better is None or fast.duration_s < better.duration_s):
                        better = fast
            elif scene is not None and len(q) > 2:
                better = time_optimal(q, v, a)
                if better is not None and not _certified(self.ctx, self.arm, better.q, scene,
                                                         extra_radius_m):  # fmt: skip
                    better = None
            if better is not None and better.duration_s < timed.duration_s:
                timed = better
        if len(timed.times) < 2:
            return
        self.segments.append(Segment(self.arm, kind, self.t + timed.times, timed.q, part))
        self.t += timed.duration_s

    def still(self, kind: str, q: NDArray[np.float64], part: str | None, until: float) -> None:
        if until - self.t <= 1e-9:
            return
        self.segments.append(
            Segment(self.arm, kind, np.array([self.t, until]), np.stack([q, q]), part)
        )
        self.t = until

    def wait(self, dt: float) -> None:
        self.t += dt


def _near_contact(
    tcp: NDArray[np.float64], slow_m: tuple[float, float] | None
) -> NDArray[np.bool_]:
    """(k,) bool: the waypoints of a tool line through TCP positions tcp (k, 3) within
    ``slow_m`` (start, end) metres of its ends along it (all of them for None)."""
    if slow_m is None:
        return np.ones(len(tcp), dtype=bool)
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(tcp, axis=0), axis=1))])
    start, end = slow_m
    return ((start > 0.0) & (along <= start)) | ((end > 0.0) & (along >= along[-1] - end))


def _certified(
    ctx: PlanContext,
    arm: str,
    q: NDArray[np.float64],
    scene: ArmScene,
    extra_radius_m: float,
) -> bool:
    """Whether the polyline through q (k, 6) keeps the joint limits and is free in
    ``scene`` at the plan's motion resolution (all its states in one batch)."""
    model = ctx.model
    if np.any(q < model.lower_rad) or np.any(q > model.upper_rad):
        return False
    return scene.first_invalid(path_states(q, ctx.resolution_rad(arm, extra_radius_m))) < 0


def _back_off(
    ctx: PlanContext,
    arm: str,
    q: NDArray[np.float64],
    scene: ArmScene,
    distance_m: float,
) -> NDArray[np.float64]:
    """Joint path backing the tool off ``distance_m`` along its axis (or half that, or
    a little along it and up, or straight up); StepFailure if every one is blocked."""
    T = ctx.kin[arm].tcp(q)
    why = ""
    z = T[:3, 2]
    up = np.array([0.0, 0.0, distance_m])
    for offset in (-distance_m * z, -0.5 * distance_m * z, up - 0.25 * distance_m * z, up):
        res = follow(ctx.kin[arm], ctx.arms[arm], line_poses(T, np.asarray(offset, float)), q,
                     step_m=ctx.step_m)  # fmt: skip
        if res.q is None:
            why = res.reason
            continue
        hit = _free_path(scene, res.q[1:])
        if hit:
            why = hit
            continue
        return res.q
    raise StepFailure(f"arm {arm} cannot retract: {why}")


def _release(
    ctx: PlanContext,
    line: _Timeline,
    events: list[Event],
    state: ArmState,
    q_other: NDArray[np.float64],
    parts: Mapping[str, NDArray[np.float64]],
) -> ArmState:
    """Vent the vacuum and retract: the arm lets go of the part it holds."""
    assert state.holding is not None
    name = state.holding[0]
    events.append(Event(line.t, line.arm, "release", name))
    line.still("release", state.q, name, line.t + SUCTION_S)
    events.append(Event(line.t, line.arm, "suction_off", name))
    scene = ctx.scene(line.arm, q_other, parts, phase="retract", touching=(name,))
    with ctx.stats.timed("retract"):
        q = _back_off(ctx, line.arm, state.q, scene, RETRACT_M)
    line.move("retract", q, None, straight=True, slow_m=(CONTACT_ZONE_M, 0.0))
    return ArmState(q[-1], grip_m=state.grip_m)


def _go_home(
    ctx: PlanContext,
    line: _Timeline,
    state: ArmState,
    q_other: NDArray[np.float64],
    parts: Mapping[str, NDArray[np.float64]],
) -> ArmState:
    """An idle arm (holding nothing) goes home first: where it retracted to after
    letting go is often in the way of the other arm's placement. It stays when
    there is no free path."""
    home = ctx.workcell.home(line.arm)
    if np.allclose(state.q, home):
        return state
    scene = ctx.scene(line.arm, q_other, parts, phase="transit")
    coarse = ctx.scene(line.arm, q_other, parts, phase="transit", coarse=True)
    with ctx.stats.timed("transit"):
        tr = ctx.joint_path(scene, coarse, line.arm, state.q, home, ("home", line.arm))
    if tr.q is None:
        return state
    line.move("transit", tr.q, None, straight=False, scene=scene)
    return ArmState(tr.q[-1], grip_m=state.grip_m)


def _regrasp(
    ctx: PlanContext,
    line: _Timeline,
    events: list[Event],
    state: ArmState,
    q_other: NDArray[np.float64],
    placed: Mapping[str, NDArray[np.float64]],
    parts: Mapping[str, NDArray[np.float64]],
    next_part: str,
    next_arm: NextArm | None,
) -> tuple[ArmState, bool]:
    """Release, retract and grip a placed part clear of ``next_part``'s way; the
    state unchanged (still holding) and False when no such grip is found."""
    assert state.holding is not None
    name = state.holding[0]
    scene = ctx.scene(line.arm, q_other, parts, phase="retract", touching=(name,))
    reasons: list[str] = []
    with ctx.stats.timed("regrasp"):
        try:
            back = _back_off(ctx, line.arm, state.q, scene, RETRACT_M)
        except StepFailure as err:
            _LOG.debug("arm %s keeps holding %r: %s", line.arm, name, err.cause)
            return state, False
        found = plan_regrasp(ctx, line.arm, back[-1], q_other, placed, parts, next_part,
                             reasons, next_arm)  # fmt: skip
    if found is None:
        _LOG.debug("arm %s keeps holding %r: %s", line.arm, name, "; ".join(reasons[:3]))
        return state, False
    transit_q, approach_q, hold_name, grasp = found
    events.append(Event(line.t, line.arm, "release", name))
    line.still("release", state.q, name, line.t + SUCTION_S)
    events.append(Event(line.t, line.arm, "suction_off", name))
    line.move("retract", back, None, straight=True, slow_m=(CONTACT_ZONE_M, 0.0))
    # Timed along a spline when that is certified in the scene the transit was planned in.
    transit_scene = ctx.scene(line.arm, q_other, parts, phase="regrasp")
    line.move("transit", transit_q, None, straight=False, scene=transit_scene)
    line.move("approach", approach_q, None, straight=True, slow_m=(0.0, CONTACT_ZONE_M))
    on, until = hold_events(line.arm, line.t, hold_name, grasp.width_m)
    events += on
    line.still("hold", approach_q[-1], hold_name, until)
    ctx.stats.regrasps += 1
    return held_state(approach_q[-1], hold_name, grasp), True


def _free_path(scene: ArmScene, q: NDArray[np.float64]) -> str:
    """ "" when every configuration of q (k, 6) is free, else what a hit is.
    Checked in bisection order: a blocked path usually fails within a few checks."""
    n = len(q) - 1
    order = np.concatenate([[0], bisection_order(n)]) if n > 0 else np.zeros(1, np.int64)
    first = scene.first_invalid(q, order)
    return "" if first < 0 else scene.explain(q[order[first]])


def _insert_options(
    ctx: PlanContext,
    arm: str,
    part: str,
    T_tcp_part: NDArray[np.float64],
    tcp_path: NDArray[np.float64],
    scene: ArmScene,
    q_near: NDArray[np.float64],
    reasons: list[str],
    alone: ArmScene,
    by_other: list[bool],
) -> Iterator[NDArray[np.float64]]:
    """Joint paths following the finishing path, one per IK branch that works (lazily).
    ``by_other`` gets True when a branch is blocked only by the other arm (free in
    ``alone``, the scene without it)."""
    kin = ctx.kin[arm]
    extra = ctx.part_reach_m(part, T_tcp_part)
    for sol in kin.ik(tcp_path[0], q_near):
        deadline.check(f"insert of {part!r} by arm {arm!r}, IK branch {_branch(sol.branch)}")
        res = follow(kin, ctx.arms[arm], tcp_path, sol.q, step_m=ctx.step_m, extra_radius_m=extra)
        if res.q is None:
            reasons.append(f"insert on branch {_branch(sol.branch)}: {res.reason}")
            continue
        hit = _free_path(scene, res.q)
        if hit:
            reasons.append(f"insert on branch {_branch(sol.branch)}: {hit}")
            if not by_other[0] and not _free_path(alone, res.q):
                by_other[0] = True
            continue
        yield res.q


def _pick_options(
    ctx: PlanContext,
    arm: str,
    part: str,
    T_grasp: NDArray[np.float64],
    T_tcp_part: NDArray[np.float64],
    approach_scene: ArmScene,
    lift_scene: ArmScene,
    q_near: NDArray[np.float64],
    reasons: list[str],
) -> Iterator[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """(approach, lift) joint paths, one pair per IK branch that works (lazily)."""
    kin, coll = ctx.kin[arm], ctx.arms[arm]
    T_pre = T_grasp.copy()
    T_pre[:3, 3] -= PRE_GRASP_M * T_grasp[:3, 2]
    extra = ctx.part_reach_m(part, T_tcp_part)
    for sol in kin.ik(T_pre, q_near):
        label = f"pick on branch {_branch(sol.branch)}"
        deadline.check(f"{label} of {part!r} by arm {arm!r}")
        app = follow(kin, coll, np.stack([T_pre, T_grasp]), sol.q, step_m=ctx.step_m)
        if app.q is None:
            reasons.append(f"{label}: {app.reason}")
            continue
        hit = _free_path(approach_scene, app.q)
        if hit:
            reasons.append(f"{label}, approach: {hit}")
            continue
        lift = follow(kin, coll, line_poses(T_grasp, np.array([0.0, 0.0, PRE_GRASP_M])),
                      app.q[-1], step_m=ctx.step_m, extra_radius_m=extra)  # fmt: skip
        if lift.q is None:
            reasons.append(f"{label}, lift: {lift.reason}")
            continue
        hit = _free_path(lift_scene, lift.q[1:])
        if hit:
            reasons.append(f"{label}, lift: {hit}")
            continue
        yield app.q, lift.q


class _lazy:
    """Items of an iterator computed on first demand and kept (timed under ``phase``)."""

    def __init__(self, it: Iterator, ctx: PlanContext, phase: str) -> None:
        self._it, self._ctx, self._phase = it, ctx, phase
        self._items: list = []
        self._done = False

    def get(self, k: int):
        while len(self._items) <= k and not self._done:
            with self._ctx.stats.timed(self._phase):
                try:
                    self._items.append(next(self._it))
                except StopIteration:
                    self._done = True
        return self._items[k] if k < len(self._items) else None


def _pre_insert(
    ctx: PlanContext,
    arm: str,
    insert_q: NDArray[np.float64],
    scene: ArmScene,
    extra: float,
    part: str,
    T_tcp_part: NDArray[np.float64],
    top_z: float,
) -> list[NDArray[np.float64]] | None:
    """Joint paths of straight lines, in order, into the finishing path's start: from up to
    ``PRE_INSERT_M`` further back along its first direction, and before that
    straight down from above ``top_z`` (the top of the parts placed), so the carry
    does not have to thread the part into the narrow gap where the finishing path
    begins. None when not even the start itself is free for the carried part."""
    kin = ctx.kin[arm]
    T0 = kin.tcp(insert_q[0])
    T1 = kin.tcp(insert_q[min(len(insert_q) - 1, 1)])
    back = T0[:3, 3] - T1[:3, 3]
    norm = float(np.linalg.norm(back))
    if not scene(insert_q[0]):
        return None
    if norm < 1e-9:
        return [insert_q[:1]]
    back /= norm
    for dist in (PRE_INSERT_M, 0.5 * PRE_INSERT_M):
        T_far = T0.copy()
        T_far[:3, 3] += dist * back
        res = follow(kin, ctx.arms[arm], np.stack([T0, T_far]), insert_q[0], step_m=ctx.step_m,
                     extra_radius_m=extra)  # fmt: skip
        if res.q is None or _free_path(scene, res.q):
            continue
        pieces = [res.q[::-1].copy()]
        drop = _drop(ctx, arm, res.q[-1], scene, extra, part, T_tcp_part, top_z)
        if drop is not None:
            pieces.insert(0, drop[::-1].copy())
        return pieces
    return [insert_q[:1]]


def _drop(
    ctx: PlanContext,
    arm: str,
    q: NDArray[np.float64],
    scene: ArmScene,
    extra: float,
    part: str,
    T_tcp_part: NDArray[np.float64],
    top_z: float,
) -> NDArray[np.float64] | None:
    """Joint path lifting the carried part straight up from q until its lowest point
    is ``DROP_CLEARANCE_M`` above ``top_z`` (or half that rise); None when it is
    there already or both are blocked."""
    kin = ctx.kin[arm]
    T = kin.tcp(q)
    hull = ctx.shapes[part].hull
    T_part = T @ T_tcp_part
    lowest = float((hull @ T_part[:3, :3].T)[:, 2].min() + T_part[2, 3])
    rise = top_z + DROP_CLEARANCE_M - lowest
    if rise < DROP_CLEARANCE_M:
        return None
    for dz in (rise, 0.5 * rise):
        res = follow(kin, ctx.arms[arm], line_poses(T, np.array([0.0, 0.0, dz])), q,
                     step_m=ctx.step_m, extra_radius_m=extra)  # fmt: skip
        if res.q is None or _free_path(scene, res.q[1:]):
            continue
        return res.q
    return None


def _leaving_room(
    ctx: PlanContext, arm: str, inserts: _lazy, next_arm: NextArm | None
) -> Iterator[int]:
    """Indices of the insert options (up to 8) in the order to try them: those whose end,
    where the arm then holds, leaves the next arm a way in (``next_arm``) first."""
    later = []
    for j in range(8):
        insert = inserts.get(j)
        if insert is None:
            break
        if next_arm is not None and in_the_way(room(ctx, arm, insert[-1], next_arm), next_arm):
            later.append(j)
            continue
        yield j
    yield from later


def _branch(b: object) -> str:
    s = getattr(b, "shoulder", 0), getattr(b, "elbow", 0), getattr(b, "wrist", 0)
    return "".join("+" if v > 0 else "-" for v in s)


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
    """Plan placing ``part`` (step ``index``) by ``arm``; raises ``StepFailure``.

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
    line_p, line_o = _Timeline(ctx, arm, t0), _Timeline(ctx, other, t0)
    everything = {**placed, **staged}
    # Each arm's fingers as they are: the other's on the part it holds.
    ctx.set_grip(other, s_o.grip_m)
    ctx.set_grip(arm, s_p.grip_m)
    if s_p.holding is not None:
        s_p = _release(ctx, line_p, events, s_p, s_o.q, everything)
    ctx.set_grip(arm, grasp.width_m)
    if s_o.holding is None:
        line_o.wait(line_p.t - t0)
        s_o = _go_home(ctx, line_o, s_o, s_p.q, everything)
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
    inserts = _lazy(_insert_options(ctx, arm, part, T_tcp_part, tcp_path, ins_scene, s_p.q,
                                    reasons, alone, by_other), ctx, "insert")  # fmt: skip
    picks = _lazy(_pick_options(ctx, arm, part, T_grasp, T_tcp_part, app_scene, lift_scene,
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
    for j in _leaving_room(ctx, arm, inserts, next_arm if not last else None):
        insert = inserts.get(j)
        if j not in entries:
            with ctx.stats.timed("carry"):
                entries[j] = _pre_insert(ctx, arm, insert, carry_scene, extra, part,
                                         T_tcp_part, top_z)  # fmt: skip
        entry = entries[j]
        if entry is None:
            motions.append("the part cannot back out along its finishing path")
            continue
        for i in range(8):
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
            raise StepFailure(
                "no IK branch follows the finishing path: " + "; ".join(reasons[:3]),
                other_arm=by_other[0],
            )
        if picks.get(0) is None:
            raise StepFailure("the staged part cannot be picked: " + "; ".join(reasons[-3:]))
        # Inserts were found: what failed is getting the part to one of them.
        raise StepFailure("; ".join(dict.fromkeys(motions[-3:] or reasons[-3:])), budget)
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
        s_o = _release(ctx, line_o, events, s_o, q_hold, after)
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
        s_p, regrasped = _regrasp(ctx, line_p, events, s_p, s_o.q, now_placed, after,
                                  next_part, next_arm)  # fmt: skip
        regrasp_failed = not regrasped
    if last:
        s_p = _release(ctx, line_p, events, s_p, s_o.q, after)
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
