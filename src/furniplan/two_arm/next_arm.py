"""Where the next arm goes while this one holds: the configurations of the arm
that places the next part, along that part's whole finishing path, for each of
its grasps and IK branches; and how many of those paths a holding
configuration leaves free.

The holding arm chooses its insert branch, and where it regrasps, by these
paths rather than by the next arm's final configurations alone: a forearm
clear of where the next arm ends can still stand where it passes (the commonest
cause of a step failing, and of the restarts that followed). The paths are a
preference, sampled coarsely; the next placement still checks its own motions
in full.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.poses import invert
from furniplan.grasps.grasp import Grasp
from furniplan.robot.kinematics import ArmKinematics, IkSolution
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.caches import PlanCaches
from furniplan.two_arm.scene import Held, Layout

SAMPLES = 12
"""Poses sampled along a finishing path: a preference, so far coarser than the plan's step."""

MAX_JUMP_RAD = 0.5
"""A joint turning more than this between two samples: a branch change or singularity."""


@dataclass(frozen=True, eq=False)
class NextPath:
    """One way the next arm brings its part home.

    grasp: the grasp it holds the part with; q: (m, 6) float, its configurations
    from the finishing path's start to the final pose (free of the floor, itself
    and the parts placed before, at the samples).
    """

    grasp: Grasp
    q: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class NextArm:
    """The paths of ``arm`` placing ``part``; the first ``n_chosen`` are those of its
    first grasp (the best, the one its step tries first)."""

    arm: str
    part: str
    paths: tuple[NextPath, ...]
    n_chosen: int


def next_arm_paths(
    motion: ArmMotion, caches: PlanCaches, part: str, arm: str, grasps: Sequence[Grasp]
) -> NextArm:
    """The paths of ``arm`` bringing ``part`` home with ``grasps`` (the best first).
    Each grasp's paths depend on nothing an attempt changes (the parts placed before
    are those of the order): they are kept in ``caches`` across restarts."""
    paths: list[NextPath] = []
    n_chosen = 0
    for k, g in enumerate(grasps):
        found = grasp_paths(motion, caches, part, arm, g)[0]
        paths += found
        if k == 0:
            n_chosen = len(found)
    return NextArm(arm, part, tuple(paths), n_chosen)


def grasp_paths(
    motion: ArmMotion, caches: PlanCaches, part: str, arm: str, grasp: Grasp
) -> tuple[tuple[NextPath, ...], int]:
    """The paths of one grasp, and how many IK branches were left out unsure (a joint
    jumping between samples, which the fine path may not)."""
    key = (part, arm, grasp.T_part_tcp.tobytes(), round(float(grasp.width_m), 6))
    found = caches.next_arm.get(key)
    if found is None:
        with motion.stats.timed("next_arm"):
            found = caches.next_arm[key] = _paths(motion, part, arm, grasp)
    return found


def blocked_by(
    motion: ArmMotion,
    caches: PlanCaches,
    holder: tuple[str, NDArray[np.float64]],
    part: str,
    arm: str,
    grasp: Grasp,
) -> bool:
    """Whether ``arm`` surely cannot insert ``part`` with ``grasp`` while the holding
    arm stays where it is (``holder``: its name and configuration): every IK branch
    meets the floor, itself, the parts placed before or the holding arm at some pose
    of the finishing path (the insert reaches those very poses on its branch), or has
    no IK there."""
    paths, unsure = grasp_paths(motion, caches, part, arm, grasp)
    if unsure:
        return False
    return room(motion, *holder, NextArm(arm, part, paths, len(paths)))[1] == 0


def _paths(
    motion: ArmMotion, part: str, arm: str, grasp: Grasp
) -> tuple[tuple[NextPath, ...], int]:
    problem = motion.problem
    order = problem.order
    before = {n: problem.final_pose(n) for n in order[: order.index(part)]}
    T_tcp_part = invert(grasp.T_part_tcp)
    tcp_path = problem.sequence.finishing_path(part) @ grasp.T_part_tcp
    kin = problem.kin[arm]
    prev = motion.set_grip(arm, grasp.width_m)
    try:
        scene = motion.scene(arm, Layout(None, before, held=Held(part, T_tcp_part)), "next_arm")
        out = []
        unsure = 0
        idx = np.unique(np.linspace(0, len(tcp_path) - 1, SAMPLES).round().astype(int))
        poses = tcp_path[idx]
        for sol in kin.ik(poses[0]):
            q, sure = _sampled(kin, poses, sol)
            if q is not None and scene.first_invalid(q) < 0:
                out.append(NextPath(grasp, q))
            unsure += not sure
    finally:
        motion.set_grip(arm, prev)
    return tuple(out), unsure


def _sampled(
    kin: ArmKinematics, poses: NDArray[np.float64], start: IkSolution
) -> tuple[NDArray[np.float64] | None, bool]:
    """(m, 6) configurations on ``start``'s branch at the TCP ``poses`` (m, 4, 4), each
    nearest the one before, or None when one has none (sure) or jumps (not sure)."""
    qs = [start.q]
    for T in poses[1:]:
        q = kin.ik_on_branch(T, start.branch, qs[-1])
        if q is None:
            return None, True
        if float(np.max(np.abs(q - qs[-1]))) > MAX_JUMP_RAD:
            return None, False
        qs.append(q)
    return np.array(qs), True


def room(
    motion: ArmMotion,
    hold_arm: str,
    q_hold: NDArray[np.float64],
    nxt: NextArm,
    q_after: NDArray[np.float64] | None = None,
) -> tuple[int, int]:
    """(paths of the first grasp, paths in all) that ``hold_arm`` at ``q_hold`` leaves
    free to the next arm and its part, all along; with ``q_after`` (where the holding
    arm goes while the next arm stays at the end), free at the end of them too."""
    with motion.stats.timed("next_arm"):
        return _room(motion, q_hold, nxt, q_after)


def _room(
    motion: ArmMotion,
    q_hold: NDArray[np.float64],
    nxt: NextArm,
    q_after: NDArray[np.float64] | None,
) -> tuple[int, int]:
    free = [False] * len(nxt.paths)
    by_grasp: dict[int, list[int]] = {}
    for k, p in enumerate(nxt.paths):
        by_grasp.setdefault(id(p.grasp), []).append(k)
    prev = motion.grips[nxt.arm]
    try:
        for ks in by_grasp.values():
            grasp = nxt.paths[ks[0]].grasp
            motion.set_grip(nxt.arm, grasp.width_m)
            held = Held(nxt.part, invert(grasp.T_part_tcp))
            scene = motion.scene(nxt.arm, Layout(q_hold, {}, held=held), "next_arm")
            after = None
            if q_after is not None:
                after = motion.scene(nxt.arm, Layout(q_after, {}, held=held), "next_arm")
            for k in ks:
                q = nxt.paths[k].q
                free[k] = scene.first_invalid(q) < 0 and (after is None or after(q[-1]))
    finally:
        motion.set_grip(nxt.arm, prev)
    return sum(free[: nxt.n_chosen]), sum(free)


def in_the_way(room_left: tuple[int, int], nxt: NextArm) -> bool:
    """Whether a holding pose with ``room_left`` (from ``room``) blocks the next arm:
    every path of the first grasp (or, when that grasp has none, every path)."""
    if nxt.n_chosen:
        return room_left[0] == 0
    return bool(nxt.paths) and room_left[1] == 0
