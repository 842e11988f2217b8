"""Holds on placed parts: the regrasp of the holding arm (the paper's future-work
grasp planner), and the hold an idle arm takes.

When the arm holding the part it has just placed stands in the way of the
next part, or its grip would not keep the assembly still as that part comes
home, it moves its grip elsewhere on the placed sub-assembly (the paper:
"grasp the assembly in a different location to allow the arm in assemble
mode to continue its work"): it releases its part, retracts, moves to a grasp
on a placed part whose tool and arm keep clear of the next part's finishing
path (and the space in front of its start) and with which the assembly stays
put under the next insertion's push (``steadiness.py``), approaches and holds
again. An arm holding nothing while the other arm is to place a part takes
such a hold the same way, from where it stands (``plan_regrasp``).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import coal
import numpy as np
from numpy.typing import NDArray

from furniplan import deadline
from furniplan.geometry.poses import segment_frame
from furniplan.grasps.grasp import Grasp, GraspCandidate
from furniplan.grasps.grasp_options import CupSpots, GraspOptions
from furniplan.grasps.tool_grasps import friction_of, tool_grasps
from furniplan.plan import Event
from furniplan.robot.arm_collision import ArmCollisionModel
from furniplan.robot.mesh_poses import MeshPose
from furniplan.two_arm.arm_motion import ArmMotion
from furniplan.two_arm.arm_state import ArmState
from furniplan.two_arm.caches import PlanCaches
from furniplan.two_arm.cartesian import follow
from furniplan.two_arm.next_arm import NextArm, room
from furniplan.two_arm.problem import Problem
from furniplan.two_arm.scene import ArmScene, Layout
from furniplan.two_arm.steadiness import steady
from furniplan.two_arm.tool_moves import PRE_GRASP_M, SUCTION_S

_LOG = logging.getLogger(__name__)
# Cup points searched per face: in effect every point of its grid.
ALL_POINTS = 1000
_HOLD_POINTS_PER_FACE = 5
_MAX_OPTIONS = 24
_MAX_TRANSITS = 4
# Hold grasps are ranked by their clearance from the next part's way and from the
# other arm's corridor, each counted up to this much.
_ENOUGH_M = 0.15
_CORRIDOR_RADIUS_M = 0.06
_BLOCK_SAMPLES = 10
# The space in front of the next part's path start that its carry passes through.
_ENTRY_M = 0.15


def next_part_sweep(problem: Problem, name: str) -> list[MeshPose]:
    """Meshes of part ``name`` along its finishing path and up to ``_ENTRY_M`` back
    from its start along the path's first direction: where the next part passes."""
    path = problem.sequence.finishing_path(name)
    idx = np.unique(np.linspace(0, len(path) - 1, _BLOCK_SAMPLES).round().astype(int))
    poses = [path[i] for i in idx]
    back = path[0][:3, 3] - path[min(1, len(path) - 1)][:3, 3]
    norm = float(np.linalg.norm(back))
    if norm > 1e-9:
        for d in (0.25, 0.5, 0.75, 1.0):
            T = path[0].copy()
            T[:3, 3] += d * _ENTRY_M * back / norm
            poses.append(T)
    model = problem.shapes[name].model
    return [(model, T) for T in poses]


def _corridor(problem: Problem, arm: str, name: str) -> MeshPose:
    """A capsule from part ``name`` at the start of its finishing path to ``arm``'s
    shoulder: roughly where that arm's links are while it brings the part in."""
    p0 = problem.sequence.finishing_path(name)[0]
    a = p0[:3, :3] @ problem.shapes[name].centre + p0[:3, 3]
    b = np.asarray(problem.workcell.shoulder_centre(arm), dtype=float)
    T, length = segment_frame(a, b)
    return coal.Capsule(_CORRIDOR_RADIUS_M, length), T


def blocks(motion: ArmMotion, arm: str, q: NDArray[np.float64], sweep: Sequence[MeshPose]) -> bool:
    """Whether ``arm`` at ``q`` touches the next part anywhere along its sweep."""
    return bool(motion.arms[arm].hits_meshes(q, list(sweep)))


def spread_points(cands: Sequence[GraspCandidate], k: int) -> dict[int, list[list[GraspCandidate]]]:
    """Per face, up to k cup points of ``cands`` (each with its spins) spread over the
    face: the best first, then each farthest from the points taken. The best-scored
    points crowd the face's centre, often just where the next part or the other arm
    comes in."""
    faces: dict[int, dict[bytes, list[GraspCandidate]]] = {}
    for c in cands:
        faces.setdefault(c.grasp.face_index, {}).setdefault(c.point.tobytes(), []).append(c)
    out: dict[int, list[list[GraspCandidate]]] = {}
    for face, points in faces.items():
        groups = list(points.values())
        where = np.array([g[0].point for g in groups])
        taken = [0]
        gap = np.linalg.norm(where - where[0], axis=1)
        while len(taken) < min(k, len(groups)):
            taken.append(int(np.argmax(gap)))
            gap = np.minimum(gap, np.linalg.norm(where - where[taken[-1]], axis=1))
        out[face] = [groups[i] for i in taken]
    return out


def _hold_grasps(
    problem: Problem, caches: PlanCaches, arm: str, placed: Sequence[str], next_part: str
) -> list[tuple[str, Grasp]]:
    """(part, grasp) to hold with ``arm``'s tool, the most recently placed parts first;
    a few points per face, spread over it, faces in turn (the faces point different
    ways); parallel grasps spread over the part."""
    tool = problem.workcell.tool_of(arm)
    # The same for every attempt that asks again: kept in the caches.
    key = (tool.spec, tuple(placed), next_part)
    known = caches.hold_grasps.get(key)
    if known is not None:
        return known
    out: list[tuple[str, Grasp]] = []
    for name in reversed(placed):
        present = tuple(n for n in (*placed, next_part) if n != name)
        options = GraspOptions(
            problem.config.seed, CupSpots(ALL_POINTS, spins=2), friction_of(problem.config)
        )
        cands = tool_grasps(tool, problem.assembly.part(name), problem.assembly, present, options)
        faces = list(spread_points(cands, _HOLD_POINTS_PER_FACE).values())
        for k in range(_HOLD_POINTS_PER_FACE):
            out += [(name, c.grasp) for pts in faces if k < len(pts) for c in pts[k]]
    caches.hold_grasps[key] = out
    return out


@dataclass(frozen=True, eq=False)
class RegraspRequest:
    """A grip asked of ``arm`` on a part of ``placed`` (name → pose), among ``parts``
    (name → pose, placed and staged), with the other arm still at ``q_other``, out of
    the way of ``next_part``, those keeping the placed parts still as it comes home
    first (``steadiness.steady``; ``steady_only``: no other); ``next_arm``: the other
    arm's ways of bringing that part home, when known."""

    arm: str
    q_other: NDArray[np.float64]
    placed: Mapping[str, NDArray[np.float64]]
    parts: Mapping[str, NDArray[np.float64]]
    next_part: str
    next_arm: NextArm | None = None
    steady_only: bool = False


@dataclass(frozen=True, eq=False)
class _Regrasp:
    """A ``RegraspRequest`` by an arm standing at ``q_start`` (free, retracted)."""

    ask: RegraspRequest
    q_start: NDArray[np.float64]

    @property
    def arm(self) -> str:
        return self.ask.arm


@dataclass(eq=False)
class _Tally:
    """Why hold grasps were passed over (kind → how many) and why tries failed."""

    counts: dict[str, int]
    reasons: list[str]


@dataclass(frozen=True, eq=False)
class _HoldOption:
    """A hold grasp the arm reaches free: ``grasp`` on part ``name`` at ``q_grasp``;
    ``rank``: (−next arm's ways free, −of them all along, −clearance), best first."""

    rank: tuple[float, ...]
    name: str
    grasp: Grasp
    q_grasp: NDArray[np.float64]


# The scene of coming to a grasp on each part, by part and arm model (the tool as it
# comes to the grasp): made when a configuration first needs it.
_Scenes = dict[tuple[str, ArmCollisionModel], ArmScene]


def plan_regrasp(
    motion: ArmMotion,
    caches: PlanCaches,
    ask: RegraspRequest,
    q_start: NDArray[np.float64],
    reasons: list[str],
) -> tuple[NDArray[np.float64], NDArray[np.float64], str, Grasp] | None:
    """(transit, approach) joint paths from ``q_start`` (free, retracted) to a hold
    grasp on a placed part that keeps clear of the next part, the part and grasp;
    None when there is none (``reasons`` says why).

    Of the hold grasps the arm reaches free of everything, those that stay
    farthest from the next part's way are tried first: the other arm must bring
    the part there. Grasps leaving more of the other arm's ways (``ask.next_arm``)
    free all along come first. A grasp's approach (straight along the tool axis)
    is followed and checked when the grasp is tried; one that is blocked passes to
    the next grasp."""
    req = _Regrasp(ask, q_start)
    held_grip = motion.grips[ask.arm]
    kinds = ("not keeping the assembly still", "in the next part's way", "blocked",
             "approach blocked")  # fmt: skip
    tally = _Tally(dict.fromkeys(kinds, 0), reasons)
    scenes: _Scenes = {}
    options = _hold_options(motion, caches, req, scenes, tally)
    k = 0  # transits tried
    for option in options:
        if k >= _MAX_TRANSITS:
            break
        tried, found = _regrasp_via(motion, req, option, k, scenes, tally)
        k += tried
        if found is not None:
            return found
    if k == 0:
        why = ", ".join(f"{n} {what}" for what, n in tally.counts.items() if n)
        reasons.append(f"no hold grasp on a placed part keeps clear of the next part ({why})")
    motion.set_grip(ask.arm, held_grip)  # it keeps holding its part
    return None


def _hold_options(
    motion: ArmMotion,
    caches: PlanCaches,
    req: _Regrasp,
    scenes: _Scenes,
    tally: _Tally,
) -> list[_HoldOption]:
    """Up to ``_MAX_OPTIONS`` hold grasps the arm reaches free, best first (ties in
    the order found); ``tally`` counts the grasps passed over and why."""
    problem, ask = motion.problem, req.ask
    arm = ask.arm
    sweep = next_part_sweep(problem, ask.next_part)
    corridor = [_corridor(problem, problem.other(arm), ask.next_part)]
    ranked: list[tuple[tuple[float, ...], int, _HoldOption]] = []
    for name, g in _hold_grasps(problem, caches, arm, list(ask.placed), ask.next_part):
        if len(ranked) >= _MAX_OPTIONS:
            break
        deadline.check(f"hold grasps of arm {arm!r} on {name!r} before {ask.next_part!r}")
        unsteady = not steady(problem, caches, ask.placed, name, ask.next_part).stays
        if unsteady and ask.steady_only:
            tally.counts["not keeping the assembly still"] += 1
            continue
        motion.set_grip(arm, g.width_m)  # the fingers as they come to this grasp
        option = _hold_option(motion, req, (name, g), (sweep, corridor), scenes, tally)
        if option is not None:
            # After leaving the other arm its ways: holds that keep the parts still.
            rank = (*option.rank[:2], float(unsteady), *option.rank[2:])
            ranked.append((rank, len(ranked), option))
    ranked.sort(key=lambda r: (r[0], r[1]))
    return [r[2] for r in ranked]


def _hold_option(
    motion: ArmMotion,
    req: _Regrasp,
    grip: tuple[str, Grasp],
    ways: tuple[list[MeshPose], list[MeshPose]],
    scenes: _Scenes,
    tally: _Tally,
) -> _HoldOption | None:
    """The first IK solution of ``grip`` (a grasp on a part) that keeps out of the next
    part's sweep, is free and has where to start its approach, ranked; ``ways``: (the
    next part's sweep, the other arm's corridor)."""
    ask = req.ask
    name, g = grip
    arm, coll, kin = ask.arm, motion.arms[ask.arm], motion.problem.kin[ask.arm]
    sweep, corridor = ways
    T_grasp = ask.placed[name] @ g.T_part_tcp
    T_pre = _pre_grasp(T_grasp)
    for sol in kin.ik(T_grasp, req.q_start):
        if blocks(motion, arm, sol.q, sweep):
            tally.counts["in the next part's way"] += 1
            continue
        scene = scenes.get((name, coll))
        if scene is None:
            layout = Layout(ask.q_other, ask.parts, touching=(name,))
            scene = scenes[(name, coll)] = motion.scene(arm, layout, "regrasp")
        if not scene(sol.q):
            tally.counts["blocked"] += 1
            continue
        # Where the approach along the tool axis starts, on the grasp's branch; the
        # approach itself is followed and checked only for the grasps tried.
        q_pre = kin.ik_on_branch(T_pre, sol.branch, sol.q)
        if q_pre is None:
            tally.counts["approach blocked"] += 1
            continue
        gap = min(coll.clearance(sol.q, meshes=sweep, floor=False), _ENOUGH_M) + min(
            coll.clearance(sol.q, meshes=corridor, floor=False), _ENOUGH_M
        )
        # First of all: leave the other arm ways to bring the next part home, all
        # along them (and its final pose free of where this arm retracts to).
        nxt = ask.next_arm
        free = (0, 0) if nxt is None else room(motion, arm, sol.q, nxt, q_pre)
        return _HoldOption((-free[0], -free[1], -gap), name, g, sol.q)
    return None


def _regrasp_via(
    motion: ArmMotion,
    req: _Regrasp,
    option: _HoldOption,
    k: int,
    scenes: _Scenes,
    tally: _Tally,
) -> tuple[int, tuple[NDArray[np.float64], NDArray[np.float64], str, Grasp] | None]:
    """(1 if a transit was tried else 0, the regrasp by ``option`` or None): its
    approach followed back from the grasp, then transit ``k`` to the approach's start."""
    ask = req.ask
    arm, name, g = ask.arm, option.name, option.grasp
    motion.set_grip(arm, g.width_m)
    coll = motion.arms[arm]
    T_grasp = ask.placed[name] @ g.T_part_tcp
    # The approach along the tool axis, found backwards from the grasp.
    app = follow(motion.problem.kin[arm], coll, np.stack([T_grasp, _pre_grasp(T_grasp)]),
                 option.q_grasp, step_m=motion.problem.step_m)  # fmt: skip
    if app.q is None or scenes[(name, coll)].first_invalid(app.q) >= 0:
        tally.counts["approach blocked"] += 1
        return 0, None
    q_app = app.q[::-1].copy()
    deadline.check(f"regrasp transit {k + 1} of arm {arm!r} to {name!r}")
    transit = motion.scenes(arm, Layout(ask.q_other, ask.parts), "regrasp")
    if not transit.fine(req.q_start):
        tally.reasons.append(f"the retracted arm is not free: {transit.fine.explain(req.q_start)}")
        return 1, None
    key = ("regrasp", ask.next_part, arm, name, str(k))
    tr = motion.joint_path(transit, req.q_start, q_app[0], key)
    if tr.q is None:
        tally.reasons.append(f"regrasp of {name!r}: no transit ({tr.status})")
        return 1, None
    rank = option.rank
    _LOG.debug(
        "arm %s holds %r instead, tool axis %s, next arm's paths free %d, %d; "
        "clearance %.3f m",
        arm, name, np.round(T_grasp[:3, 2], 2), -rank[0], -rank[1], -rank[2],
    )  # fmt: skip
    return 1, (tr.q, q_app, name, g)


def _pre_grasp(T_grasp: NDArray[np.float64]) -> NDArray[np.float64]:
    """(4, 4) the TCP ``PRE_GRASP_M`` back along its axis from ``T_grasp``."""
    T_pre = T_grasp.copy()
    T_pre[:3, 3] -= PRE_GRASP_M * T_grasp[:3, 2]
    return T_pre


def hold_events(arm: str, t: float, name: str, width_m: float) -> tuple[list[Event], float]:
    """Events of gripping placed part ``name`` at time t (``width_m`` between the jaws'
    pads; 0 for a cup), and the time it holds."""
    hold = Event(t + SUCTION_S, arm, "hold", name, width_m)
    return [Event(t, arm, "grip", name), hold], t + SUCTION_S


def held_state(q: NDArray[np.float64], name: str, grasp: Grasp) -> ArmState:
    """The arm holding placed part ``name`` with ``grasp`` at configuration q."""
    T_tcp_part = np.asarray(np.linalg.inv(grasp.T_part_tcp), dtype=np.float64)
    return ArmState(q, (name, T_tcp_part), grasp.width_m)
