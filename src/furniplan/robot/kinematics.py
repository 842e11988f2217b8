"""Forward and inverse kinematics of a UR arm mounted in the world.

Forward kinematics is the standard-DH chain in numpy, batched over
configurations. Inverse kinematics is closed form (``ur_analytic_ik``, whose
base frame is the DH base frame and whose end frame is the flange, DH frame 6;
both checked against the numpy chain in the tests): up to 8 branches per pose.

A branch is named by three signs that stay constant along any motion that
avoids the three singularities of the UR arm:

- ``shoulder``: sign of the wrist centre (DH frame 5 origin) along x of DH
  frame 1; it flips when the wrist centre crosses the shoulder singularity
  (the cylinder of radius d4 around joint 1).
- ``elbow``: sign of q3; it flips when the elbow straightens (q3 = 0).
- ``wrist``: sign of sin(q5); it flips when axes 4 and 6 line up (q5 = 0, pi).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from types import ModuleType
from typing import Any

import numpy as np
import ur_analytic_ik
from numpy.typing import ArrayLike, NDArray

from furniplan.robot.arm import ArmModel

_TWO_PI = 2.0 * np.pi
# The branch signs as the kernels take them, by (shoulder, elbow, wrist).
_SIGNS = {
    (a, b, c): np.array([a, b, c], dtype=np.int64)
    for a in (-1, 1)
    for b in (-1, 1)
    for c in (-1, 1)
}


def dh_frames(model: ArmModel, q: ArrayLike) -> NDArray[np.float64]:
    """Poses of DH frames 0..6 in the base frame.

    q: (..., 6) float, joint angles, radians.
    Returns (..., 7, 4, 4) float: frame 0 is the base (identity), frame k moves
    with joint k, frame 6 is the flange.
    """
    q = np.asarray(q, dtype=float)
    batch = q.shape[:-1]
    c, s = np.cos(q)[..., None], np.sin(q)[..., None]
    C = dh_link_constants(model)
    # T_{k-1,k} = Rz(q_k) C_k: the rotation about z mixes only the first two rows.
    links = np.empty((*batch, 6, 4, 4))
    links[..., 0, :] = c * C[:, 0, :] - s * C[:, 1, :]
    links[..., 1, :] = s * C[:, 0, :] + c * C[:, 1, :]
    links[..., 2:, :] = C[:, 2:, :]

    frames = np.empty((*batch, 7, 4, 4))
    frames[..., 0, :, :] = np.eye(4)
    for k in range(6):
        frames[..., k + 1, :, :] = frames[..., k, :, :] @ links[..., k, :, :]
    return frames


def dh_link_constants(model: ArmModel) -> NDArray[np.float64]:
    """(6, 4, 4) float: C_k = Tz(d_k) Tx(a_k) Rx(alpha_k), the joint-independent
    part of each DH link transform."""
    key = (model.d1, model.a2, model.a3, model.d4, model.d5, model.d6)
    cached = _DH_CACHE.get(key)
    if cached is None:
        d, a, alpha = model.dh_d, model.dh_a, model.dh_alpha
        ca, sa = np.cos(alpha), np.sin(alpha)
        cached = np.zeros((6, 4, 4))
        cached[:, 0, 0] = 1.0
        cached[:, 0, 3] = a
        cached[:, 1, 1] = ca
        cached[:, 1, 2] = -sa
        cached[:, 2, 1] = sa
        cached[:, 2, 2] = ca
        cached[:, 2, 3] = d
        cached[:, 3, 3] = 1.0
        cached.setflags(write=False)
        _DH_CACHE[key] = cached
    return cached


_DH_CACHE: dict[tuple[float, ...], NDArray[np.float64]] = {}


@dataclass(frozen=True, order=True)
class Branch:
    """An IK branch: each field is +1 or -1 (see the module docstring)."""

    shoulder: int
    elbow: int
    wrist: int


def branch_signs(model: ArmModel, q: ArrayLike) -> NDArray[np.int8]:
    """Branch signs (shoulder, elbow, wrist) of configurations.

    q: (..., 6) float. Returns (..., 3) int8 of +1 / -1 (exact zeros count +1).
    """
    q = np.asarray(q, dtype=float)
    frames = dh_frames(model, q)
    wrist_centre = frames[..., 5, :3, 3]
    radial = np.cos(q[..., 0]) * wrist_centre[..., 0] + np.sin(q[..., 0]) * wrist_centre[..., 1]
    values = np.stack([radial, q[..., 2], np.sin(q[..., 4])], axis=-1)
    return np.where(values >= 0.0, 1, -1).astype(np.int8)


def branch_of(model: ArmModel, q: ArrayLike) -> Branch:
    """The ``Branch`` of one configuration q: (6,)."""
    shoulder, elbow, wrist = (int(v) for v in branch_signs(model, q))
    return Branch(shoulder, elbow, wrist)


def wrap_to_limits(
    model: ArmModel, q: ArrayLike, q_ref: ArrayLike | None = None
) -> NDArray[np.float64] | None:
    """The configuration equivalent to q (joint by joint, modulo 2 pi) that lies
    within the joint limits and is closest to ``q_ref`` (default: zeros).

    q, q_ref: (6,) float. Returns (6,) float, or None if some joint has no
    equivalent within its limits.
    """
    wrapped, ok = _wrap_many(model, np.asarray(q, dtype=float)[None, :], q_ref)
    return wrapped[0] if ok[0] else None


def _wrap_many(
    model: ArmModel, q: NDArray[np.float64], q_ref: ArrayLike | None
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """``wrap_to_limits`` for (n, 6) q: returns (n, 6) angles and (n,) validity."""
    ref = np.zeros(6) if q_ref is None else np.asarray(q_ref, dtype=float)
    lo, hi = model.lower_rad - 1e-12, model.upper_rad + 1e-12
    # The equivalent nearest the reference; if it lies outside the limits, the
    # nearest one inside is one period back towards them (distance grows monotonically).
    out = q + _TWO_PI * np.round((ref - q) / _TWO_PI)
    out = np.where(out > hi, out - _TWO_PI, out)
    out = np.where(out < lo, out + _TWO_PI, out)
    ok = np.all((out >= lo) & (out <= hi), axis=1)
    return np.clip(out, model.lower_rad, model.upper_rad), ok


@dataclass(frozen=True, eq=False)
class IkSolution:
    """One IK branch for a pose. q: (6,) float radians, within the joint limits."""

    q: NDArray[np.float64]
    branch: Branch


@dataclass(frozen=True, eq=False)
class ArmKinematics:
    """Kinematics of one arm mounted in the world.

    model: the arm model.
    T_world_base: (4, 4) float, the DH base frame in the world.
    T_flange_tcp: (4, 4) float, the tool centre point in the flange frame.
    """

    model: ArmModel
    T_world_base: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
    T_flange_tcp: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))

    @cached_property
    def _solver(self) -> ModuleType:
        return getattr(ur_analytic_ik, self.model.name)  # type: ignore[no-any-return]

    @cached_property
    def _kernels(self) -> ModuleType:
        # Loaded on first use: the compiled kernels load numba, which reach checks
        # without planning (``furniplan inspect``) need not.
        from furniplan.motion import ik_kernels

        return ik_kernels

    @cached_property
    def _dh(self) -> NDArray[np.float64]:
        return np.ascontiguousarray(dh_link_constants(self.model))

    @cached_property
    def T_base_world(self) -> NDArray[np.float64]:
        return np.array(np.linalg.inv(self.T_world_base), dtype=np.float64)

    @cached_property
    def T_tcp_flange(self) -> NDArray[np.float64]:
        return np.array(np.linalg.inv(self.T_flange_tcp), dtype=np.float64)

    def link_frames(self, q: ArrayLike) -> NDArray[np.float64]:
        """World poses of DH frames 0..6. q: (..., 6) -> (..., 7, 4, 4)."""
        return self.T_world_base @ dh_frames(self.model, q)

    def flange(self, q: ArrayLike) -> NDArray[np.float64]:
        """World pose of the flange. q: (..., 6) -> (..., 4, 4)."""
        return self.link_frames(q)[..., 6, :, :]

    def tcp(self, q: ArrayLike) -> NDArray[np.float64]:
        """World pose of the tool centre point. q: (..., 6) -> (..., 4, 4)."""
        return self.flange(q) @ self.T_flange_tcp

    def ik(self, T_world_tcp: ArrayLike, q_ref: ArrayLike | None = None) -> list[IkSolution]:
        """Every IK branch (up to 8) placing the TCP at ``T_world_tcp`` (4, 4).

        Each branch's angles are the equivalent (modulo 2 pi) within the joint
        limits closest to ``q_ref`` (default: zeros); branches with no such
        equivalent are dropped. Sorted by distance to ``q_ref`` when given,
        else by branch.
        """
        T_base_flange = self.T_base_world @ np.asarray(T_world_tcp, dtype=float) @ self.T_tcp_flange
        raw = self._solver.inverse_kinematics(np.ascontiguousarray(T_base_flange))
        if not raw:
            return []
        qs, ok = _wrap_many(self.model, np.array(raw), q_ref)
        qs = qs[ok]
        # Every branch shares the wrist centre, fixed by the flange pose.
        wrist_centre = T_base_flange[:3, 3] - self.model.d6 * T_base_flange[:3, 2]
        radial = np.cos(qs[:, 0]) * wrist_centre[0] + np.sin(qs[:, 0]) * wrist_centre[1]
        values = np.stack([radial, qs[:, 2], np.sin(qs[:, 4])], axis=-1)
        signs = np.where(values >= 0.0, 1, -1)
        if q_ref is None:
            order = np.lexsort(signs.T[::-1])
        else:
            order = np.argsort(np.linalg.norm(qs - np.asarray(q_ref, dtype=float), axis=1))
        return [IkSolution(qs[i], Branch(*signs[i].tolist())) for i in order]

    def ik_on_branch(
        self, T_world_tcp: NDArray[np.float64], branch: Branch, q_ref: NDArray[np.float64]
    ) -> NDArray[np.float64] | None:
        """The solution of ``ik`` on ``branch`` nearest ``q_ref`` (6,), or None: the same
        answer as filtering ``ik(T_world_tcp, q_ref)``, with less work per call (paths
        followed by IK call it for every few millimetres).

        Solved first by the compiled closed form (``ik_kernels.ur_ik``, each solution
        checked by forward kinematics); where that finds none on the branch (a wrist
        singularity, a pose it does not reach to its tolerance), by ``ur_analytic_ik``."""
        kernels = self._kernels
        T_base_flange = np.ascontiguousarray(self.T_base_world @ T_world_tcp @ self.T_tcp_flange)
        signs = _SIGNS[(branch.shoulder, branch.elbow, branch.wrist)]
        q_ref = np.array(q_ref, dtype=np.float64)  # contiguous and writable, as compiled
        q, found = kernels.ik_on_branch(
            T_base_flange, self._dh, signs, q_ref, self.model.lower_rad, self.model.upper_rad
        )
        if found:
            return q
        raw = self._solver.inverse_kinematics(T_base_flange)
        if not raw:
            return None
        wx = T_base_flange[0, 3] - self.model.d6 * T_base_flange[0, 2]
        wy = T_base_flange[1, 3] - self.model.d6 * T_base_flange[1, 2]
        q, found = kernels.on_branch(
            np.array(raw), wx, wy, signs, q_ref, self.model.lower_rad, self.model.upper_rad
        )
        return q if found else None

    def branch_arrays(self, branch: Branch) -> tuple[NDArray[Any], ...]:
        """What the compiled ``ik_on_branch`` takes on ``branch`` besides the pose and
        reference: (T_base_world, T_tcp_flange, DH constants, branch signs, lower,
        upper limits), for kernels that solve it in a loop (``motion.follow_kernel``)."""
        signs = _SIGNS[(branch.shoulder, branch.elbow, branch.wrist)]
        model = self.model
        return (self.T_base_world, self.T_tcp_flange, self._dh, signs, model.lower_rad,
                model.upper_rad)  # fmt: skip

    def ik_closest(
        self, T_world_tcp: ArrayLike, q_ref: ArrayLike, same_branch: bool = False
    ) -> NDArray[np.float64] | None:
        """The IK solution nearest ``q_ref`` (Euclidean in joint space), or None.

        same_branch: only accept the branch ``q_ref`` is on.
        """
        sols = self.ik(T_world_tcp, q_ref)
        if same_branch:
            branch = branch_of(self.model, q_ref)
            sols = [s for s in sols if s.branch == branch]
        return sols[0].q if sols else None

    def branch(self, q: ArrayLike) -> Branch:
        """The branch of configuration q: (6,)."""
        return branch_of(self.model, q)
