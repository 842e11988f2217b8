"""An arm letting go or taking hold in a placement: it vents and retracts along its
tool axis (or backs off another way); an idle arm takes a hold on a placed part, or
goes home out of the way; and a holding arm may move its grip to a placed part clear
of the next part's way (a regrasp)."""

from __future__ import annotations

import logging

import numpy as np
from numpy.typing import NDArray

from furniplan.grasps.grasp import Grasp
from furniplan.plan import Event
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.arm_state import ArmState
from furniplan.two_arm.caches import PlanCaches
from furniplan.two_arm.cartesian import follow, line_poses
from furniplan.two_arm.failures import PlacementFailed
from furniplan.two_arm.placement_options import free_path
from furniplan.two_arm.regrasp import RegraspRequest, held_state, hold_events, plan_regrasp
from furniplan.two_arm.scene import ArmScene, Layout
from furniplan.two_arm.timeline import Timeline
from furniplan.two_arm.tool_moves import CONTACT_ZONE_M, RETRACT_M, SUCTION_S

_LOG = logging.getLogger(__name__)


def back_off(
    motion: ArmMotion,
    arm: str,
    q: NDArray[np.float64],
    scene: ArmScene,
    distance_m: float,
) -> NDArray[np.float64]:
    """Joint path backing the tool off ``distance_m`` along its axis (or half that, or
    a little along it and up, or straight up); PlacementFailed if every one is blocked."""
    kin = motion.problem.kin[arm]
    T = kin.tcp(q)
    why = ""
    z = T[:3, 2]
    up = np.array([0.0, 0.0, distance_m])
    for offset in (-distance_m * z, -0.5 * distance_m * z, up - 0.25 * distance_m * z, up):
        res = follow(kin, motion.arms[arm], line_poses(T, np.asarray(offset, float)), q,
                     step_m=motion.problem.step_m)  # fmt: skip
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
    motion: ArmMotion,
    line: Timeline,
    events: list[Event],
    state: ArmState,
    layout: Layout,
) -> ArmState:
    """Ungrip (vent the cup, open the jaws) and retract: the arm lets go of the part it
    holds, in ``layout`` (the other arm where it stands, the parts)."""
    assert state.holding is not None
    name = state.holding[0]
    events.append(Event(line.t, line.arm, "release", name))
    line.still("release", state.q, name, line.t + SUCTION_S)
    events.append(Event(line.t, line.arm, "ungrip", name))
    scene = motion.scene(line.arm, Layout(layout.q_other, layout.parts, (name,)), "retract")
    with motion.stats.timed("retract"):
        q = back_off(motion, line.arm, state.q, scene, RETRACT_M)
    line.line("retract", q, None, slow_m=(CONTACT_ZONE_M, 0.0))
    return ArmState(q[-1], grip_m=state.grip_m)


def go_home(motion: ArmMotion, line: Timeline, state: ArmState, layout: Layout) -> ArmState:
    """An idle arm (holding nothing) goes home first: where it retracted to after
    letting go is often in the way of the other arm's placement. It stays when
    there is no free path."""
    home = motion.problem.workcell.home(line.arm)
    if np.allclose(state.q, home):
        return state
    scenes = motion.scenes(line.arm, layout, "transit")
    with motion.stats.timed("transit"):
        tr = motion.joint_path(scenes, state.q, home, ("home", line.arm))
    if tr.q is None:
        return state
    line.path("transit", tr.q, None, scenes.fine)
    return ArmState(tr.q[-1], grip_m=state.grip_m)


def regrasp_held(
    motion: ArmMotion,
    caches: PlanCaches,
    line: Timeline,
    events: list[Event],
    state: ArmState,
    ask: RegraspRequest,
) -> tuple[ArmState, bool]:
    """Release, retract and grip a placed part clear of the next part's way (``ask``);
    the state unchanged (still holding) and False when no such grip is found."""
    assert state.holding is not None
    name = state.holding[0]
    scene = motion.scene(line.arm, Layout(ask.q_other, ask.parts, (name,)), "retract")
    reasons: list[str] = []
    with motion.stats.timed("regrasp"):
        try:
            back = back_off(motion, line.arm, state.q, scene, RETRACT_M)
        except PlacementFailed as err:
            _LOG.debug("arm %s keeps holding %r: %s", line.arm, name, err.cause)
            return state, False
        found = plan_regrasp(motion, caches, ask, back[-1], reasons)
    if found is None:
        _LOG.debug("arm %s keeps holding %r: %s", line.arm, name, "; ".join(reasons[:3]))
        return state, False
    events.append(Event(line.t, line.arm, "release", name))
    line.still("release", state.q, name, line.t + SUCTION_S)
    events.append(Event(line.t, line.arm, "ungrip", name))
    line.line("retract", back, None, slow_m=(CONTACT_ZONE_M, 0.0))
    motion.stats.regrasps += 1
    return _grip(motion, (line, events), found, ask), True


def take_hold(
    motion: ArmMotion,
    caches: PlanCaches,
    line: Timeline,
    events: list[Event],
    state: ArmState,
    ask: RegraspRequest,
) -> tuple[ArmState, str]:
    """An arm holding nothing grips a placed part (``ask``) from where it stands:
    its new state and ""; or its state unchanged and why it found no hold."""
    reasons: list[str] = []
    with motion.stats.timed("hold"):
        found = plan_regrasp(motion, caches, ask, state.q, reasons)
    if found is None:
        return state, "; ".join(reasons[:3]) or "no hold grasp found"
    motion.stats.holds_taken += 1
    return _grip(motion, (line, events), found, ask), ""


def _grip(
    motion: ArmMotion,
    timeline: tuple[Timeline, list[Event]],
    found: tuple[NDArray[np.float64], NDArray[np.float64], str, Grasp],
    ask: RegraspRequest,
) -> ArmState:
    """The arm's transit, approach and grip of a hold that ``plan_regrasp`` found, on
    its timeline (with its events); the arm's state holding then."""
    line, events = timeline
    transit_q, approach_q, hold_name, grasp = found
    # Timed along a spline when that is certified in the scene the transit was planned in.
    transit_scene = motion.scene(line.arm, Layout(ask.q_other, ask.parts), "regrasp")
    line.path("transit", transit_q, None, transit_scene)
    line.line("approach", approach_q, None, slow_m=(0.0, CONTACT_ZONE_M))
    on, until = hold_events(line.arm, line.t, hold_name, grasp.width_m)
    events += on
    line.still("hold", approach_q[-1], hold_name, until)
    return held_state(approach_q[-1], hold_name, grasp)
