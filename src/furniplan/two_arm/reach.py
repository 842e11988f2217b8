"""The reach report: can either arm reach each part where it must be held?

Checked before any arm motion is planned, so an assembly too big for the cell
fails at once with numbers. Three levels:

0. Room: the arms stand outside the assembly (parts wait beside them, outside
   its footprint), so no arm's base may lie within the footprint.
1. Distance: the part's nearest surface point (at its final pose and at the
   start of its finishing path) within the TCP reach of some shoulder.
2. Grasps: some suction grasp of the part has an IK solution for some arm at
   both poses. The message gives the nearest flange-to-shoulder distance
   against the flange reach (the tool stands out along the face normal).

A refusal at levels 1 and 2 also names the UR models that would reach the part
from the same bases with the same tools (``robot/reach_models.py``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import NoReturn

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull

from furniplan.errors import BudgetExhausted, NoPlanPossible
from furniplan.geometry.assembly import Assembly
from furniplan.grasps.grasp import Grasp
from furniplan.robot.reach_models import (
    models_reaching_points,
    models_reaching_poses,
    models_text,
)
from furniplan.robot.workcell import Workcell
from furniplan.sequence.plan import DisassemblyPlan


def _where(k: int) -> str:
    return "at its final pose" if k == 0 else "at the start of its finishing path"


def _both(workcell: Workcell) -> str:
    return "both arms" if len(workcell.arm_names) == 2 else "every arm"


def check_bases_outside(assembly: Assembly, workcell: Workcell) -> None:
    """Raise ``NoPlanPossible`` when the assembly's footprint (its convex hull seen
    from above) covers an arm's base."""
    points = np.vstack([p.world_mesh.vertices[:, :2] for p in assembly.parts])
    hull = ConvexHull(points)
    lo, hi = points.min(axis=0), points.max(axis=0)
    for arm in workcell.arm_names:
        base = workcell.mount(arm).T_world_base[:2, 3]
        # Each row (a, b, c) of the hull's equations: a x + b y + c <= 0 inside.
        depth = -float((hull.equations[:, :2] @ base + hull.equations[:, 2]).max())
        if depth > 0.0:
            size = hi - lo
            raise NoPlanPossible(
                f"the assembly is out of reach of {_both(workcell)}: its footprint "
                f"({size[0]:.2f} × {size[1]:.2f} m, x {lo[0]:.2f}..{hi[0]:.2f}, "
                f"y {lo[1]:.2f}..{hi[1]:.2f} m) covers the base of arm {arm!r} at "
                f"({base[0]:.2f}, {base[1]:.2f}) m by {depth:.2f} m; the arms work from "
                "outside the furniture: scale it down or move the arms apart"
            )


def check_part_distance(assembly: Assembly, plan: DisassemblyPlan, workcell: Workcell) -> None:
    """Raise ``NoPlanPossible`` when the assembly covers an arm's base, or for the
    first part (in assembly order) whose nearest point lies beyond every arm's TCP
    reach, at its final pose or path start."""
    check_bases_outside(assembly, workcell)
    reaches = np.array([workcell.tcp_reach_of(a) for a in workcell.arm_names])
    shoulders = np.array([workcell.shoulder_centre(a) for a in workcell.arm_names])
    for name in plan.assembly_order:
        part = assembly.part(name)
        hull = np.asarray(part.mesh.convex_hull.vertices, dtype=float)
        path = plan.finishing_path(name)
        posed = [hull @ T[:3, :3].T + T[:3, 3] for T in (path[-1], path[0])]
        for k, pts in enumerate(posed):
            d = np.linalg.norm(pts[None, :, :] - shoulders[:, None, :], axis=2).min(axis=1)
            if np.all(d > reaches):
                i = int(np.argmin(d - reaches))
                raise NoPlanPossible(
                    f"part {name!r} {_where(k)} is out of reach of {_both(workcell)}: its "
                    f"nearest point is {d[i]:.2f} m from arm {workcell.arm_names[i]}'s "
                    f"shoulder, beyond the {reaches[i]:.2f} m its tool tip reaches "
                    f"({(d[i] - reaches[i]) * 1e3:.0f} mm short); "
                    + models_text(_models_reaching_points(workcell, posed)),
                    part=name,
                )


def _models_reaching_points(
    workcell: Workcell, posed: list[NDArray[np.float64]]
) -> tuple[str, ...]:
    """The other UR models that, on the cell's bases with its tools, bring the tool
    tip within reach of some point of the part at each of its poses."""
    mounts = {
        a: (workcell.mount(a).T_world_base, workcell.tool_of(a).length_m)
        for a in workcell.arm_names
    }
    return models_reaching_points(mounts, posed, skip=tuple(workcell.arm_models.values()))


def reachable_grasps(
    workcell: Workcell, arm: str, grasps: Sequence[Grasp], poses: Sequence[NDArray[np.float64]]
) -> list[int]:
    """Indices of ``grasps`` with an IK solution for ``arm`` at every part pose of ``poses``."""
    return list(_reachable(workcell, arm, grasps, poses))


def _reachable(
    workcell: Workcell, arm: str, grasps: Sequence[Grasp], poses: Sequence[NDArray[np.float64]]
) -> Iterator[int]:
    """``reachable_grasps``, one index at a time (the caller may stop at the first)."""
    kin = workcell.kinematics(arm)
    for i, g in enumerate(grasps):
        if all(kin.ik(T @ g.T_part_tcp) for T in poses):
            yield i


def check_grasp_reach(
    name: str,
    grasps_by_arm: Mapping[str, Sequence[Grasp]],
    plan: DisassemblyPlan,
    workcell: Workcell,
    staging_problem: Callable[[str, Grasp], str | None],
) -> None:
    """Raise ``NoPlanPossible`` when no grasp of part ``name`` (by each arm's tool:
    ``grasps_by_arm``) is reachable by any arm
    at both its final pose and the start of its finishing path, or when every such
    grasp leaves the part nowhere to wait: ``staging_problem(arm, grasp)`` says why
    the part cannot wait for that arm with that grasp, or None. With parallel-jaw
    grasps among them (a finite sample) it is ``BudgetExhausted`` instead: not proven."""
    path = plan.finishing_path(name)
    poses = (path[-1], path[0])
    problems: list[str] = []
    for arm in workcell.arm_names:
        grasps = grasps_by_arm[arm]
        for i in _reachable(workcell, arm, grasps, poses):
            problem = staging_problem(arm, grasps[i])
            if problem is None:
                return
            problems.append(problem)
    # The jaws' grasps are a finite sample of where they may hold the part (a cup's
    # cover every flat face): with them, what none of them does is not proven.
    sampled = any(g.face_index < 0 for gs in grasps_by_arm.values() for g in gs)
    if problems:
        text = (
            f"part {name!r} cannot be staged within reach of {_both(workcell)}: with every "
            f"grasp an arm reaches at its final pose, {problems[0]}"
        )
        _refuse(text, name, sampled)
    nearest = nearest_flange(poses, grasps_by_arm, workcell)
    text = (
        f"part {name!r} is out of reach of {_both(workcell)}: no grasp of its "
        f"{sum(len(g) for g in grasps_by_arm.values())} has an inverse-kinematics solution "
        f"at both its final pose and the start of its finishing path ({nearest}); "
        + models_text(models_reaching_grasps(poses, grasps_by_arm, workcell))
    )
    _refuse(text, name, sampled)


def _refuse(text: str, part: str, sampled: bool) -> NoReturn:
    """No plan for ``part``, for the reason ``text``: proven, or, when the grasps that
    failed include the jaws' (a finite ``sampled`` set), the end of a sample."""
    if sampled:
        raise BudgetExhausted(
            f"{text}; not proven impossible: the parallel-jaw grasps tried are a sample",
            "planning both arms",
            text,
            part=part,
        )
    raise NoPlanPossible(text, part=part)


def nearest_flange(
    poses: Sequence[NDArray[np.float64]],
    grasps_by_arm: Mapping[str, Sequence[Grasp]],
    workcell: Workcell,
) -> str:
    """The nearest any grasp brings an arm's flange to its shoulder against the
    flange's reach, in words (the tool stands out along the flange's axis)."""
    best, best_k, best_arm = np.inf, 0, workcell.arm_names[0]
    for k, T in enumerate(poses):
        for arm in workcell.arm_names:
            shoulder = workcell.shoulder_centre(arm)
            for g in grasps_by_arm[arm]:
                T_tcp = T @ g.T_part_tcp
                flange = T_tcp[:3, 3] - workcell.tool_of(arm).length_m * T_tcp[:3, 2]
                d = float(np.linalg.norm(flange - shoulder))
                if d < best:
                    best, best_k, best_arm = d, k, arm
    reach = workcell.model_of(best_arm).reach_m(0.0)
    where = f"nearest: {_where(best_k)}, the flange {best:.2f} m from arm {best_arm}'s shoulder"
    if best > reach:
        return f"{where}, {(best - reach) * 1e3:.0f} mm beyond its reach of {reach:.2f} m"
    return (
        f"{where}, within its reach of {reach:.2f} m: the grasps need orientations "
        "the arm cannot take there within its joint limits"
    )


def models_reaching_grasps(
    poses: Sequence[NDArray[np.float64]],
    grasps_by_arm: Mapping[str, Sequence[Grasp]],
    workcell: Workcell,
) -> tuple[str, ...]:
    """The other UR models with an inverse-kinematics solution, on some arm's base with
    its tool, for some grasp of that arm at every pose of ``poses``."""
    mounts = {
        a: (workcell.mount(a).T_world_base, workcell.tool_of(a).T_flange_tcp)
        for a in workcell.arm_names
    }
    pose_sets = {
        a: [np.array([T @ g.T_part_tcp for T in poses]) for g in grasps_by_arm[a]]
        for a in workcell.arm_names
    }
    return models_reaching_poses(mounts, pose_sets, skip=tuple(workcell.arm_models.values()))
