"""The motion of one rigid part among fixed obstacles: OMPL's RRT-Connect.

Two spaces: "R3", the paper's translation-only search over the part's
position with its orientation held, and "SE3", position and rotation. The
validity test is any callable on a (4, 4) pose ``T_world_part``, so the wrapper
knows nothing of meshes. Consecutive states are checked at ``resolution_m``:
no point of the part moves farther than that between two checks (rotation is
weighted by twice the part's radius because OMPL's SO(3) distance is half the
rotation angle).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob
from ompl import geometric as og
from scipy.spatial.transform import Rotation

from furniplan.motion.ompl_query import QueryStop, quiet, set_ompl_seed, solve_rrt_connect
from furniplan.motion.result import MotionResult

SPACES = ("R3", "SE3")

CHECKS_PER_RRT_S = 5000
"""Validity checks one second of ``time_s`` buys: a query stops after
``CHECKS_PER_RRT_S * time_s`` checks (about a second of one part's checks on
one core), so the same seed gives the same answer on any machine and load."""


@dataclass(frozen=True)
class RrtQuery:
    """Where a part goes: from ``T_start`` to ``T_goal`` (both (4, 4)), its origin
    within ``bounds`` ((2, 3) float, metres).

    lead_ins: (4, 4) poses the caller knows to be reached from ``T_start`` by a free
    straight motion; each is an extra start state of the start tree and a path from
    one begins with that straight motion. An exact fit (a panel in a groove) leaves
    only a sliver of free space around the start, which uniform sampling almost
    never hits; a lead-in out along the free axis gets the tree past it.
    """

    T_start: NDArray[np.float64]
    T_goal: NDArray[np.float64]
    bounds: NDArray[np.float64]
    lead_ins: tuple[NDArray[np.float64], ...] = ()


@dataclass(frozen=True)
class RrtSettings:
    """How a query searches.

    space: "R3" keeps ``T_start``'s rotation all along (the goal's rotation is
        ignored); "SE3" also rotates.
    resolution_m: largest motion of any point of the part between two checks.
    radius_m: distance of the part's farthest point from its origin (SE3 only).
    time_s: the budget, as ``CHECKS_PER_RRT_S * time_s`` validity checks.
    seed: OMPL seed (non-zero) set just before the query.
    deadline: ``time.monotonic()`` value past which the query stops with
        ``PlanningTimeout`` (the command's deadline); never a "no path".
    """

    resolution_m: float
    space: str = "SE3"
    radius_m: float = 0.0
    time_s: float = 2.0
    seed: int = 1
    simplify: bool = True
    deadline: float | None = None


def rrt_connect(
    is_valid: Callable[[NDArray[np.float64]], bool], query: RrtQuery, settings: RrtSettings
) -> MotionResult:
    """Plan ``query`` with OMPL's RRT-Connect, as ``settings`` say."""
    if settings.space not in SPACES:
        raise ValueError(f"unknown space {settings.space!r}; valid spaces are: {', '.join(SPACES)}")
    t0 = time.perf_counter()
    with quiet():
        poses, status, checks = _solve(is_valid, query, settings)
    return MotionResult(poses, status, time.perf_counter() - t0, checks, True)


def _solve(
    is_valid: Callable[[NDArray[np.float64]], bool], query: RrtQuery, settings: RrtSettings
) -> tuple[NDArray[np.float64] | None, str, int]:
    """The query itself: (poses or None, status text, validity calls)."""
    set_ompl_seed(settings.seed)
    T_start, T_goal = query.T_start, query.T_goal
    lead_ins = [np.asarray(T, dtype=float) for T in query.lead_ins]
    R_fixed = np.asarray(T_start, dtype=float)[:3, :3].copy()
    rotate = settings.space == "SE3"
    state_space = _state_space(query.bounds, rotate, settings.radius_m)

    def to_pose(state) -> NDArray[np.float64]:
        if rotate:
            q = state.rotation()
            return quaternion_pose((q.w, q.x, q.y, q.z), (state.getX(), state.getY(), state.getZ()))
        T = np.eye(4)
        T[:3, :3] = R_fixed
        T[:3, 3] = (state[0], state[1], state[2])
        return T

    checks = [0]

    def valid(state) -> bool:
        checks[0] += 1
        return bool(is_valid(to_pose(state)))

    si = ob.SpaceInformation(state_space)
    si.setStateValidityChecker(valid)
    # OMPL takes the resolution as a fraction of the space's maximum extent.
    si.setStateValidityCheckingResolution(
        min(float(settings.resolution_m) / state_space.getMaximumExtent(), 1.0)
    )
    si.setup()
    pdef = _problem(si, state_space, rotate, T_start, T_goal, lead_ins)
    time_s = settings.time_s
    stop = QueryStop(max(1, int(CHECKS_PER_RRT_S * time_s)), time_s, settings.deadline)
    status = solve_rrt_connect(si, pdef, checks, stop)
    if not pdef.hasExactSolution():
        return None, status, checks[0]
    path = pdef.getSolutionPath()
    if settings.simplify:
        og.PathSimplifier(si).simplifyMax(path)
    poses = np.array([to_pose(path.getState(i)) for i in range(path.getStateCount())])
    return _pinned_ends(poses, rotate, T_start, T_goal, lead_ins), str(status), checks[0]


def quaternion_matrix(w: float, x: float, y: float, z: float) -> NDArray[np.float64]:
    """(3, 3) rotation of the quaternion (w, x, y, z), normalised first.

    Written out rather than through scipy: it runs once per validity check, and
    scipy's ``Rotation`` costs more there than the collision query it poses.
    """
    return np.array(_rotation_rows(w, x, y, z))


def quaternion_pose(
    q: tuple[float, float, float, float], p: tuple[float, float, float]
) -> NDArray[np.float64]:
    """(4, 4) pose of the rotation of quaternion ``q`` (w, x, y, z; normalised first) and
    the position ``p``, made in one array: it runs once per validity check."""
    (r0, r1, r2), (x, y, z) = _rotation_rows(*q), p
    return np.array([[*r0, x], [*r1, y], [*r2, z], [0.0, 0.0, 0.0, 1.0]])


def _rotation_rows(w: float, x: float, y: float, z: float) -> tuple[tuple[float, ...], ...]:
    """The rows of ``quaternion_matrix``, as floats."""
    n = w * w + x * x + y * y + z * z
    s = 2.0 / n if n > 0.0 else 0.0
    xs, ys, zs = x * s, y * s, z * s
    wx, wy, wz = w * xs, w * ys, w * zs
    xx, xy, xz = x * xs, x * ys, x * zs
    yy, yz, zz = y * ys, y * zs, z * zs
    return (
        (1.0 - (yy + zz), xy - wz, xz + wy),
        (xy + wz, 1.0 - (xx + zz), yz - wx),
        (xz - wy, yz + wx, 1.0 - (xx + yy)),
    )


def _state_space(bounds: NDArray[np.float64], rotate: bool, radius_m: float):
    """OMPL's SE(3) space (rotation weighted by twice ``radius_m``) or R3, in ``bounds``."""
    rv_bounds = ob.RealVectorBounds(3)
    for i in range(3):
        rv_bounds.setLow(i, float(bounds[0, i]))
        rv_bounds.setHigh(i, float(bounds[1, i]))
    if rotate:
        state_space = ob.SE3StateSpace()
        state_space.setBounds(rv_bounds)
        state_space.setSubspaceWeight(1, max(2.0 * float(radius_m), 1e-6))
    else:
        state_space = ob.RealVectorStateSpace(3)
        state_space.setBounds(rv_bounds)
    return state_space


def _set_state(state, T: NDArray[np.float64], rotate: bool) -> None:
    """Write the pose T (4, 4) into an OMPL state (its position only when not ``rotate``)."""
    p = T[:3, 3]
    if rotate:
        state.setXYZ(float(p[0]), float(p[1]), float(p[2]))
        x, y, z, w = Rotation.from_matrix(T[:3, :3]).as_quat()
        q = state.rotation()
        q.x, q.y, q.z, q.w = float(x), float(y), float(z), float(w)
    else:
        for i in range(3):
            state[i] = float(p[i])


def _problem(
    si,
    state_space,
    rotate: bool,
    T_start: NDArray[np.float64],
    T_goal: NDArray[np.float64],
    lead_ins: list[NDArray[np.float64]],
):
    """The problem definition: start, goal, and each lead-in as an extra start state."""
    start, goal = state_space.allocState(), state_space.allocState()
    _set_state(start, np.asarray(T_start, dtype=float), rotate)
    _set_state(goal, np.asarray(T_goal, dtype=float), rotate)

    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, goal)
    for T in lead_ins:
        state = state_space.allocState()
        _set_state(state, T, rotate)
        pdef.addStartState(state)
    return pdef


def _pinned_ends(
    poses: NDArray[np.float64],
    rotate: bool,
    T_start: NDArray[np.float64],
    T_goal: NDArray[np.float64],
    lead_ins: list[NDArray[np.float64]],
) -> NDArray[np.float64]:
    """The solution's poses, from a lead-in through the straight motion to it, with
    their ends pinned exactly to ``T_start`` and ``T_goal``."""
    # A path from a lead-in starts with the straight motion to it.
    if lead_ins:
        gaps = [float(np.linalg.norm(poses[0, :3, 3] - T[:3, 3])) for T in lead_ins]
        k = int(np.argmin(gaps))
        if gaps[k] < float(np.linalg.norm(poses[0, :3, 3] - np.asarray(T_start)[:3, 3])):
            poses[0] = lead_ins[k]
            poses = np.concatenate([np.asarray(T_start, dtype=float)[None], poses])
    # Pin the ends exactly: quaternion round trips are not bit-exact.
    poses[0] = T_start
    if rotate:
        poses[-1] = T_goal
    else:
        poses[-1, :3, 3] = np.asarray(T_goal, dtype=float)[:3, 3]
    return poses
