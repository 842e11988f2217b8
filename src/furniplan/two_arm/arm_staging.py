"""Staging for an attempt's arms and grasps: each arm's staging limits (its reach,
its tool), an inverse-kinematics test that the arm picks a staged part up, and the
staging of every part, asked once per (arms, grasps)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import partial

import numpy as np
from numpy.typing import NDArray

from furniplan.errors import NoPlanPossible
from furniplan.grasps.grasp import Grasp
from furniplan.robot.tool import ParallelJawTool, VacuumTool
from furniplan.robot.workcell import Obstacle
from furniplan.staging.rack import rack_obstacles
from furniplan.staging.reach_spots import staging_height_problem
from furniplan.staging.staged_rest import part_rack, resting_rotation
from furniplan.staging.staging import stage_parts
from furniplan.staging.staging_failure import StagingFailed
from furniplan.staging.staging_limits import Reachable, StagingFloor, StagingLimits
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.caches import PlanCaches
from furniplan.two_arm.problem import Problem
from furniplan.two_arm.scene import Layout
from furniplan.two_arm.tool_moves import PRE_GRASP_M


def staging_problem(problem: Problem, name: str, arm: str, grasp: Grasp) -> str | None:
    """Why part ``name`` cannot wait for ``arm`` lying grasp face up, or None."""
    return staging_height_problem(
        problem.assembly.part(name),
        grasp,
        problem.workcell.mount(arm).T_world_base,
        limits_for(problem, arm),
    )


def limits_for(problem: Problem, arm: str) -> StagingLimits:
    """Where ``arm`` can pick a part up from the floor: its reach, its tool."""
    wc = problem.workcell
    tool = wc.tool_of(arm)
    # Parallel jaws reach below the TCP to their fingertips: those stay off the floor.
    below = 0.5 * tool.pad_length_m if isinstance(tool, ParallelJawTool) else 0.0
    return StagingLimits(
        reach_m=wc.model_of(arm).reach_m(0.0),
        shoulder_height_m=wc.model_of(arm).d1,
        tool_length_m=tool.length_m,
        tip_below_tcp_m=below,
        jaws=tool if isinstance(tool, ParallelJawTool) else None,
        cup=tool if isinstance(tool, VacuumTool) else None,
        min_tip_deg=math.degrees(problem.tol.staged_tip_rad),
    )


def stage_for(
    motion: ArmMotion,
    caches: PlanCaches,
    arms: Mapping[str, str],
    grasps: Mapping[str, Grasp],
) -> dict[str, NDArray[np.float64]]:
    """Where the parts wait for these arms and grasps (the same answer, or the same
    ``StagingFailed``, whenever an attempt asks again: each part's spot is kept in
    ``caches.staged_parts`` by its and the earlier parts' arms and grasps)."""
    problem = motion.problem
    wc = problem.workcell
    bases = {a: wc.mount(a).T_world_base for a in wc.arm_names}
    limits = {a: limits_for(problem, a) for a in wc.arm_names}
    floor = _cell_floor(motion, caches, (bases, limits), partial(_picks_up, motion))
    return stage_parts(problem.assembly, problem.order, arms, grasps, floor, problem.sequence)


def stage_for_tools(
    motion: ArmMotion,
    caches: PlanCaches,
    arms: Mapping[str, str],
    grasps: Mapping[str, Grasp],
    motions: Mapping[str, ArmMotion],
) -> dict[str, NDArray[np.float64]]:
    """``stage_for`` where the arms change tools: each part staged for the tool its arm
    carries for it (``motions``: part → the motion of that step's tools), the base
    keep-outs of every arm as before (``motion``: the attempt's own). Each (arm, tool)
    is staged as an arm of its own at the arm's base, with that tool's limits and
    pick test."""
    tool = {n: motions[n].problem.workcell.tool_of(arms[n]).spec for n in arms}
    problem = motion.problem
    wc = problem.workcell
    by_key = {f"{arms[n]} with {tool[n]}": n for n in arms}
    bases = {a: wc.mount(a).T_world_base for a in wc.arm_names}
    bases |= {k: wc.mount(arms[n]).T_world_base for k, n in by_key.items()}
    limits = {a: limits_for(problem, a) for a in wc.arm_names}
    limits |= {k: limits_for(motions[n].problem, arms[n]) for k, n in by_key.items()}

    def reachable(key: str, T_world_tcp: NDArray[np.float64], grasp: Grasp) -> bool:
        n = by_key[key]
        return _picks_up(motions[n], arms[n], T_world_tcp, grasp)

    floor = _cell_floor(motion, caches, (bases, limits), reachable)
    keyed = {n: f"{arms[n]} with {tool[n]}" for n in arms}
    try:
        return stage_parts(problem.assembly, problem.order, keyed, grasps, floor, problem.sequence)
    except StagingFailed as err:
        raise StagingFailed(err.part, arms[err.part], err.reason) from None


def _cell_floor(
    motion: ArmMotion,
    caches: PlanCaches,
    arms: tuple[Mapping[str, NDArray[np.float64]], Mapping[str, StagingLimits]],
    reachable: Reachable,
) -> StagingFloor:
    """The cell's floor for staging: where its arms (``arms``: each staged-for arm's
    base pose and limits) pick parts up (``reachable``), its staging regions or table,
    its fixed boxes, clear of the arms at rest, each part's spot kept in ``caches``."""
    wc = motion.problem.workcell
    bases, limits = arms
    return StagingFloor(
        bases,
        limits=limits,
        reachable=reachable,
        regions=wc.staging,
        table=wc.surface.outline,
        fixed=tuple((o.name, _footprint(o)) for o in wc.fixed_boxes),
        clear=partial(clear_of_arms_at_rest, motion),
        memo=caches.staged_parts,
    )


def _footprint(o: Obstacle) -> NDArray[np.float64]:
    """(4, 2) the box's corners seen from above."""
    hx, hy = o.half_extents_m[:2]
    corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return corners @ o.T_world_box[:2, :2].T + o.T_world_box[:2, 3]


def _picks_up(motion: ArmMotion, arm: str, T_world_tcp: NDArray[np.float64], grasp: Grasp) -> bool:
    """Whether ``arm`` reaches the grasp at ``T_world_tcp`` free of the floor and itself,
    and on the same IK branch the pre-grasp point before it and the point above it."""
    kin = motion.problem.kin[arm]
    T_pre = T_world_tcp.copy()
    T_pre[:3, 3] -= PRE_GRASP_M * T_world_tcp[:3, 2]
    T_up = T_world_tcp.copy()
    T_up[2, 3] += PRE_GRASP_M
    coll = motion.arm_model(arm, grasp.width_m)
    for sol in kin.ik(T_world_tcp):
        if coll.hits_floor(sol.q) or coll.self_collides(sol.q):
            continue
        same = [s for T in (T_pre, T_up) for s in kin.ik(T, sol.q) if s.branch == sol.branch]
        if len(same) >= 2:
            return True
    return False


def clear_of_arms_at_rest(motion: ArmMotion, name: str, T_world_part: NDArray[np.float64]) -> bool:
    """Whether part ``name`` waiting at ``T_world_part`` keeps clear of every arm at
    home, where the arms start and an idle arm goes (a big part staged near a base
    can reach up into the arm standing there)."""
    wc = motion.problem.workcell
    layout = Layout(None, {name: T_world_part})
    return all(motion.scene(a, layout, "staging")(wc.home(a)) for a in wc.arm_names)


def staged_racks(
    problem: Problem,
    arms: Mapping[str, str],
    grasps: Mapping[str, Grasp],
    staged: Mapping[str, NDArray[np.float64]],
) -> dict[str, tuple[Obstacle, ...]]:
    """Part → the walls of the rack it waits in (``rack.py``), for the parts staged
    at ``staged`` that the bare floor would not hold steady."""
    out: dict[str, tuple[Obstacle, ...]] = {}
    for name, T in staged.items():
        part = problem.assembly.part(name)
        rack = part_rack(part, grasps[name], T[:3, :3], limits_for(problem, arms[name]))
        if rack is not None:
            out[name] = rack_obstacles(rack, T, f"rack of {name!r}")
    return out


def waits_in_rack(problem: Problem, name: str, arm: str, grasp: Grasp) -> bool:
    """Whether part ``name`` would wait for ``arm`` with ``grasp`` in a rack: the bare
    floor would not hold it steady where that grasp picks it."""
    part, limits = problem.assembly.part(name), limits_for(problem, arm)
    try:
        R = resting_rotation(part, grasp, limits)
    except NoPlanPossible:
        return False
    return part_rack(part, grasp, R, limits) is not None
