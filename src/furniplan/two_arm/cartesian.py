"""Tool paths in Cartesian space, followed by inverse kinematics on one branch.

A tool path is a sequence of TCP poses joined by straight-line interpolation
(translation linear, rotation by slerp). It is walked in steps, each pose
solved by IK on the branch of the previous configuration: a step is kept when
the arm's displacement bound between the two configurations stays within the
motion step (and no joint turns more than ``MAX_JOINT_STEP_RAD``), else it is
retried shorter; the next step's length is scaled from what the last one
moved. A joint that still jumps when the step has shrunk to a small fraction
of a millimetre marks a singularity or a branch flip: the path is refused.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from furniplan.robot.arm_collision import ArmCollisionModel
from furniplan.robot.kinematics import ArmKinematics, branch_of

MAX_JOINT_STEP_RAD = 0.05
_MAX_HALVINGS = 8


@dataclass(frozen=True, eq=False)
class FollowResult:
    """IK along a tool path.

    q: (m, 6) float, configurations from start to end, or None.
    poses: (m, 4, 4) float, the TCP poses they reach.
    reason: why the path cannot be followed ("" when it can).
    """

    q: NDArray[np.float64] | None
    poses: NDArray[np.float64]
    reason: str = ""

    @property
    def found(self) -> bool:
        return self.q is not None


def _log(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3,) rotation vector of a rotation matrix (closed form; scipy near a half turn)."""
    cos = min(1.0, max(-1.0, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)))
    angle = float(np.arccos(cos))
    if angle < 1e-9:
        return np.zeros(3)
    if angle > np.pi - 1e-6:
        return np.asarray(Rotation.from_matrix(R).as_rotvec(), dtype=float)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return axis * (angle / (2.0 * np.sin(angle)))


def line_poses(T_start: NDArray[np.float64], offset_world: NDArray[np.float64]) -> NDArray:
    """(2, 4, 4): ``T_start`` and the same pose moved by ``offset_world`` (3,)."""
    T_end = T_start.copy()
    T_end[:3, 3] += offset_world
    return np.stack([T_start, T_end])


def follow(
    kin: ArmKinematics,
    arm: ArmCollisionModel,
    poses: NDArray[np.float64],
    q_start: NDArray[np.float64],
    *,
    step_m: float,
    extra_radius_m: float = 0.0,
) -> FollowResult:
    """Follow TCP ``poses`` (k, 4, 4) by IK on the branch of ``q_start``.

    q_start: a configuration reaching poses[0] (to within IK tolerance).
    step_m: no point of the arm (nor of a carried part reaching
        ``extra_radius_m`` from the TCP) moves more than this between two
        consecutive configurations returned.

    The path is walked with a step that adapts to the displacement bound: each step
    aims at 0.8 of ``step_m`` (and of ``MAX_JOINT_STEP_RAD``), from what the last one
    moved per metre of path (a rotation by x counting as ``x * max(extra_radius_m,
    0.2)`` metres); a step that moves too much is retried shorter, down to
    ``2**-_MAX_HALVINGS`` of half a step, and then the path is refused. The walk is
    compiled (``motion.follow_kernel.walk``); poses the closed-form IK misses are
    solved here by ``ArmKinematics.ik_on_branch``'s fallback.
    """
    from furniplan.motion import follow_kernel as fk

    poses = np.array(poses, dtype=float)  # writable and contiguous: one compiled walk
    branch = branch_of(kin.model, q_start)
    h = 0.5 * step_m  # the next step's length along the path
    limits = np.array([step_m, h / 2**_MAX_HALVINGS, extra_radius_m, MAX_JOINT_STEP_RAD])
    path = (poses, *_segments(poses, max(extra_radius_m, 0.2)), limits)
    ik = kin.branch_arrays(branch)
    cap = 64 + 4 * len(poses) + int(np.sum(path[3]) / h)
    qs, reached = np.empty((cap, 6)), np.empty((cap, 4, 4))
    qs[0], reached[0] = np.asarray(q_start, dtype=float), poses[0]
    at, uh = np.array([0, 1, 0]), np.array([0.0, h])
    q_out, T = np.empty(6), np.empty((4, 4))
    while True:
        status = fk.walk(path, ik, arm.displacement_arrays, (at, uh, qs, reached), q_out, T)
        n = int(at[1])
        if status == fk.FULL:
            qs = np.concatenate([qs, np.empty_like(qs)])
            reached = np.concatenate([reached, np.empty_like(reached)])
            continue
        if status == fk.DONE:
            return FollowResult(qs[:n].copy(), reached[:n].copy())
        if status == fk.JUMPS:
            return FollowResult(None, reached[:n].copy(), _jump_reason(q_out, qs[n - 1], T,
                                                                       reached[n - 1]))  # fmt: skip
        q = kin.ik_on_branch(T, branch, qs[n - 1])
        if q is None:
            return FollowResult(None, reached[:n].copy(), (
                f"no IK solution on the arm's branch at tool position "
                f"({T[0, 3]:.3f}, {T[1, 3]:.3f}, {T[2, 3]:.3f}) m"
            ))  # fmt: skip
        q_out[:] = q
        at[2] = 1


def _segments(poses: NDArray[np.float64], radius: float) -> tuple[NDArray, NDArray, NDArray]:
    """Between consecutive ``poses`` (k, 4, 4): the rotation vectors (k-1, 3), their
    norms and the segments' lengths (k-1,), a rotation by x counting ``x * radius``."""
    w = np.zeros((len(poses) - 1, 3))
    angle, length = np.zeros(len(w)), np.zeros(len(w))
    for i, (T_a, T_b) in enumerate(zip(poses[:-1], poses[1:], strict=True)):
        dist = float(np.linalg.norm(T_b[:3, 3] - T_a[:3, 3]))
        w[i] = _log(T_a[:3, :3].T @ T_b[:3, :3])
        angle[i] = float(np.linalg.norm(w[i]))
        length[i] = max(dist, angle[i] * radius)
    return w, angle, length


def _jump_reason(q: NDArray, q_prev: NDArray, T: NDArray, T_prev: NDArray) -> str:
    jump = float(np.max(np.abs(q - q_prev)))
    joint = int(np.argmax(np.abs(q - q_prev))) + 1
    apart = float(np.linalg.norm(T[:3, 3] - T_prev[:3, 3]))
    return (
        f"joint {joint} jumps {jump:.2f} rad between tool poses {apart * 1e3:.2f} mm apart "
        "(a singularity or branch change on the way)"
    )
