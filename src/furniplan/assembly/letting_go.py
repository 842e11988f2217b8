"""An arm letting go in a placement: it vents and retracts along its tool axis (or
backs off another way), an idle arm goes home out of the way, and a holding arm may
move its grip to a placed part clear of the next part's way (a regrasp)."""

from __future__ import annotations

import logging
from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from furniplan.assembly.cartesian import follow, line_poses
from furniplan.assembly.context import CONTACT_ZONE_M, RETRACT_M, SUCTION_S, ArmState, PlanContext
from furniplan.assembly.failures import PlacementFailed
from furniplan.assembly.next_arm import NextArm
from furniplan.assembly.placement_options import free_path
from furniplan.assembly.regrasp import held_state, hold_events, plan_regrasp
from furniplan.assembly.scene import ArmScene
from furniplan.assembly.timeline import Timeline
from furniplan.plan import Event

_LOG = logging.getLogger(__name__)


def back_off(
    ctx: PlanContext,
    arm: str,
    q: NDArray[np.float64],
    scene: ArmScene,
    distance_m: float,
) -> NDArray[np.float64]:
    """Joint path backing the tool off ``distance_m`` along its axis (or half that, or
    a little along it and up, or straight up); PlacementFailed if every one is blocked."""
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
        hit = free_path(scene, res.q[1:])
        if hit:
            why = hit
            continue
        return res.q
    raise PlacementFailed(f"arm {arm} cannot retract: {why}")


def release(
    ctx: PlanContext,
    line: Timeline,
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
        q = back_off(ctx, line.arm, state.q, scene, RETRACT_M)
    line.move("retract", q, None, straight=True, slow_m=(CONTACT_ZONE_M, 0.0))
    return ArmState(q[-1], grip_m=state.grip_m)


def go_home(
    ctx: PlanContext,
    line: Timeline,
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


def regrasp_held(
    ctx: PlanContext,
    line: Timeline,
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
            back = back_off(ctx, line.arm, state.q, scene, RETRACT_M)
        except PlacementFailed as err:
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
