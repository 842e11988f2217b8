"""The options of one placement, lazily and in the order to try them: joint paths
that insert the part along its finishing path (one per IK branch, those leaving the
next arm a way in first), that approach and lift the staged part, and the straight
lines into the finishing path's start."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.geometry.poses import invert
from furniplan.motion.joint_path import bisection_order
from furniplan.two_arm.arm_motion import ArmMotion, PlanStats
from furniplan.two_arm.cartesian import follow, line_poses
from furniplan.two_arm.next_arm import NextArm, in_the_way, room
from furniplan.two_arm.scene import ArmScene
from furniplan.two_arm.step_input import StepInput
from furniplan.two_arm.tool_moves import PRE_GRASP_M

# A UR arm has up to 8 IK branches per pose: every one is an option.
IK_BRANCHES = 8


PRE_INSERT_M = 0.08


DROP_CLEARANCE_M = 0.04


def free_path(scene: ArmScene, q: NDArray[np.float64]) -> str:
    """ "" when every configuration of q (k, 6) is free, else what a hit is.
    Checked in bisection order: a blocked path usually fails within a few checks."""
    n = len(q) - 1
    order = np.concatenate([[0], bisection_order(n)]) if n > 0 else np.zeros(1, np.int64)
    first = scene.first_invalid(q, order)
    return "" if first < 0 else scene.explain(q[order[first]])


@dataclass(eq=False)
class Why:
    """Why options of one placement failed: ``reasons``, in the order found, and
    ``by_other``: some insert was blocked only by the other arm."""

    reasons: list[str] = field(default_factory=list)
    by_other: bool = False


@dataclass(frozen=True, eq=False)
class InsertScenes:
    """The tests of inserting: with the other arm where it stands, and ``alone``,
    without it (to tell whether the other arm is what blocks an insert)."""

    with_other: ArmScene
    alone: ArmScene


def insert_options(
    motion: ArmMotion,
    step: StepInput,
    scenes: InsertScenes,
    q_near: NDArray[np.float64],
    why: Why,
) -> Iterator[NDArray[np.float64]]:
    """Joint paths following the finishing path, one per IK branch that works (lazily).
    ``why.by_other`` gets True when a branch is blocked only by the other arm."""
    problem, arm, part = motion.problem, step.arm, step.part
    kin = problem.kin[arm]
    extra = problem.part_reach_m(part, invert(step.grasp.T_part_tcp))
    tcp_path = problem.sequence.finishing_path(part) @ step.grasp.T_part_tcp
    for sol in kin.ik(tcp_path[0], q_near):
        deadline.check(f"insert of {part!r} by arm {arm!r}, IK branch {_branch(sol.branch)}")
        res = follow(kin, motion.arms[arm], tcp_path, sol.q, step_m=problem.step_m,
                     extra_radius_m=extra)  # fmt: skip
        if res.q is None:
            why.reasons.append(f"insert on branch {_branch(sol.branch)}: {res.reason}")
            continue
        hit = free_path(scenes.with_other, res.q)
        if hit:
            why.reasons.append(f"insert on branch {_branch(sol.branch)}: {hit}")
            if not why.by_other and not free_path(scenes.alone, res.q):
                why.by_other = True
            continue
        yield res.q


def pick_options(
    motion: ArmMotion,
    step: StepInput,
    scenes: tuple[ArmScene, ArmScene],
    q_near: NDArray[np.float64],
    why: Why,
) -> Iterator[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """(approach, lift) joint paths, one pair per IK branch that works (lazily);
    ``scenes``: the tests of approaching and of lifting."""
    problem, arm, part = motion.problem, step.arm, step.part
    approach_scene, lift_scene = scenes
    kin, coll = problem.kin[arm], motion.arms[arm]
    T_grasp = step.T_world_staged @ step.grasp.T_part_tcp
    T_pre = T_grasp.copy()
    T_pre[:3, 3] -= PRE_GRASP_M * T_grasp[:3, 2]
    extra = problem.part_reach_m(part, invert(step.grasp.T_part_tcp))
    for sol in kin.ik(T_pre, q_near):
        label = f"pick on branch {_branch(sol.branch)}"
        deadline.check(f"{label} of {part!r} by arm {arm!r}")
        app = follow(kin, coll, np.stack([T_pre, T_grasp]), sol.q, step_m=problem.step_m)
        if app.q is None:
            why.reasons.append(f"{label}: {app.reason}")
            continue
        hit = free_path(approach_scene, app.q)
        if hit:
            why.reasons.append(f"{label}, approach: {hit}")
            continue
        lift = follow(kin, coll, line_poses(T_grasp, np.array([0.0, 0.0, PRE_GRASP_M])),
                      app.q[-1], step_m=problem.step_m, extra_radius_m=extra)  # fmt: skip
        if lift.q is None:
            why.reasons.append(f"{label}, lift: {lift.reason}")
            continue
        hit = free_path(lift_scene, lift.q[1:])
        if hit:
            why.reasons.append(f"{label}, lift: {hit}")
            continue
        yield app.q, lift.q


class Lazy:
    """Items of an iterator computed on first demand and kept (timed under ``phase``)."""

    def __init__(self, it: Iterator, stats: PlanStats, phase: str) -> None:
        self._it, self._stats, self._phase = it, stats, phase
        self._items: list = []
        self._done = False

    def get(self, k: int):
        while len(self._items) <= k and not self._done:
            with self._stats.timed(self._phase):
                try:
                    self._items.append(next(self._it))
                except StopIteration:
                    self._done = True
        return self._items[k] if k < len(self._items) else None


def turned_near(
    q_ref: NDArray[np.float64],
    pieces: tuple[NDArray[np.float64], ...],
    limits: tuple[NDArray[np.float64], NDArray[np.float64]],
) -> tuple[NDArray[np.float64], ...]:
    """The joint paths ``pieces`` (each (k, 6), run in order) turned together by whole
    turns, joint by joint, so that their first configuration lies nearest ``q_ref``
    (6,), on each joint whose turned paths stay within ``limits`` (lower, upper).

    A joint that turns more than a full circle reaches every pose twice, 2 pi apart:
    the pick and the insert, each solved near where the arm stood, may lie up to
    2 pi apart on one joint, and the carry between them would then swing the part
    the long way round. The turned paths pass through the same poses."""
    q0 = pieces[0][0]
    shift = 2.0 * np.pi * np.round((q_ref - q0) / (2.0 * np.pi))
    lower, upper = limits
    for q in pieces:
        inside = (q + shift >= lower - 1e-12).all(axis=0) & (q + shift <= upper + 1e-12).all(axis=0)
        shift = np.where(inside, shift, 0.0)
    if not shift.any():
        return pieces
    return tuple(q + shift for q in pieces)


def pre_insert(
    motion: ArmMotion,
    step: StepInput,
    insert_q: NDArray[np.float64],
    scene: ArmScene,
    top_z: float,
) -> list[NDArray[np.float64]] | None:
    """Joint paths of straight lines, in order, into the finishing path's start: from up to
    ``PRE_INSERT_M`` further back along its first direction, and before that
    straight down from above ``top_z`` (the top of the parts placed), so the carry
    does not have to thread the part into the narrow gap where the finishing path
    begins. None when not even the start itself is free for the carried part."""
    problem = motion.problem
    kin = problem.kin[step.arm]
    extra = problem.part_reach_m(step.part, invert(step.grasp.T_part_tcp))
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
        res = follow(kin, motion.arms[step.arm], np.stack([T0, T_far]), insert_q[0],
                     step_m=problem.step_m, extra_radius_m=extra)  # fmt: skip
        if res.q is None or free_path(scene, res.q):
            continue
        pieces = [res.q[::-1].copy()]
        drop = _drop(motion, step, res.q[-1], scene, top_z)
        if drop is not None:
            pieces.insert(0, drop[::-1].copy())
        return pieces
    return [insert_q[:1]]


def _drop(
    motion: ArmMotion,
    step: StepInput,
    q: NDArray[np.float64],
    scene: ArmScene,
    top_z: float,
) -> NDArray[np.float64] | None:
    """Joint path lifting the carried part straight up from q until its lowest point
    is ``DROP_CLEARANCE_M`` above ``top_z`` (or half that rise); None when it is
    there already or both are blocked."""
    problem = motion.problem
    kin = problem.kin[step.arm]
    T_tcp_part = invert(step.grasp.T_part_tcp)
    extra = problem.part_reach_m(step.part, T_tcp_part)
    T = kin.tcp(q)
    hull = problem.shapes[step.part].hull
    T_part = T @ T_tcp_part
    lowest = float((hull @ T_part[:3, :3].T)[:, 2].min() + T_part[2, 3])
    rise = top_z + DROP_CLEARANCE_M - lowest
    if rise < DROP_CLEARANCE_M:
        return None
    for dz in (rise, 0.5 * rise):
        res = follow(kin, motion.arms[step.arm], line_poses(T, np.array([0.0, 0.0, dz])), q,
                     step_m=problem.step_m, extra_radius_m=extra)  # fmt: skip
        if res.q is None or free_path(scene, res.q[1:]):
            continue
        return res.q
    return None


def leaving_room(
    motion: ArmMotion, arm: str, inserts: Lazy, next_arm: NextArm | None
) -> Iterator[int]:
    """Indices of the insert options (one per IK branch) in the order to try them: those whose end,
    where the arm then holds, leaves the next arm a way in (``next_arm``) first."""
    later = []
    for j in range(IK_BRANCHES):
        insert = inserts.get(j)
        if insert is None:
            break
        if next_arm is not None and in_the_way(room(motion, arm, insert[-1], next_arm), next_arm):
            later.append(j)
            continue
        yield j
    yield from later


def _branch(b: object) -> str:
    s = getattr(b, "shoulder", 0), getattr(b, "elbow", 0), getattr(b, "wrist", 0)
    return "".join("+" if v > 0 else "-" for v in s)
