"""The options of one placement, lazily and in the order to try them: joint paths
that insert the part along its finishing path (one per IK branch, those leaving the
next arm a way in first), that approach and lift the staged part, and the straight
lines into the finishing path's start."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.assembly.cartesian import follow, line_poses
from furniplan.assembly.context import PRE_GRASP_M, PlanContext
from furniplan.assembly.next_arm import NextArm, in_the_way, room
from furniplan.assembly.scene import ArmScene
from furniplan.motion.joint_path import bisection_order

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


def insert_options(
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
        hit = free_path(scene, res.q)
        if hit:
            reasons.append(f"insert on branch {_branch(sol.branch)}: {hit}")
            if not by_other[0] and not free_path(alone, res.q):
                by_other[0] = True
            continue
        yield res.q


def pick_options(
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
        hit = free_path(approach_scene, app.q)
        if hit:
            reasons.append(f"{label}, approach: {hit}")
            continue
        lift = follow(kin, coll, line_poses(T_grasp, np.array([0.0, 0.0, PRE_GRASP_M])),
                      app.q[-1], step_m=ctx.step_m, extra_radius_m=extra)  # fmt: skip
        if lift.q is None:
            reasons.append(f"{label}, lift: {lift.reason}")
            continue
        hit = free_path(lift_scene, lift.q[1:])
        if hit:
            reasons.append(f"{label}, lift: {hit}")
            continue
        yield app.q, lift.q


class Lazy:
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


def pre_insert(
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
        if res.q is None or free_path(scene, res.q):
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
        if res.q is None or free_path(scene, res.q[1:]):
            continue
        return res.q
    return None


def leaving_room(
    ctx: PlanContext, arm: str, inserts: Lazy, next_arm: NextArm | None
) -> Iterator[int]:
    """Indices of the insert options (one per IK branch) in the order to try them: those whose end,
    where the arm then holds, leaves the next arm a way in (``next_arm``) first."""
    later = []
    for j in range(IK_BRANCHES):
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
