"""The fast validity test of an ``ArmScene``: many configurations per call.

The numba kernels (``motion/validity_kernel.py``) pose the arm for each configuration
and clear every pair they can with conservative bounds: capsules holding the
arm's primitives, convex bounds of the parts. The few pairs they cannot clear
are decided here by the exact coal test on the real shapes, the same call the
exact mode makes. So a configuration called free is free on the real meshes,
and one called in collision is in collision there.
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping
from functools import cached_property
from typing import Protocol

import coal
import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.coal_mesh import transform3s
from furniplan.motion import validity_kernel as K
from furniplan.motion.pose_kernels import shape_poses
from furniplan.robot.arm_collision import ArmCollisionModel
from furniplan.robot.kinematics import dh_link_constants
from furniplan.robot.link_shapes import PEDESTAL, primitive_arrays
from furniplan.two_arm.part_shapes import Carried, PartShape


class CheckedScene(Protocol):
    """What the fast test reads of a scene (``scene.ArmScene`` is one)."""

    arm: ArmCollisionModel
    other: ArmCollisionModel | None
    q_other: NDArray[np.float64] | None
    shapes: Mapping[str, PartShape]
    part_poses: dict[str, NDArray[np.float64]]
    touching: tuple[str, ...]
    carried: Carried | None
    carried_free: bool
    T_flange_part: NDArray[np.float64]
    floor_z: float
    margin_m: float

    def exact_valid(self, q: NDArray[np.float64]) -> bool: ...


def _arm_arrays(arm: ArmCollisionModel) -> tuple[NDArray, ...]:
    """The kernel's view of one arm: DH constants, base, and per primitive its frame,
    pose in that frame, shape, whether it moves and whether it is a tool contact
    shape; and the self-collision pairs. Made once per arm model (whose shapes are
    fixed when it is made): not to be written (numba types read-only arrays apart,
    so they are not flagged so)."""
    known = _ARM_ARRAYS.get(arm)
    if known is not None:
        return known
    shapes = arm.shapes
    links = np.array([s.link for s in shapes])
    frame = np.where(links == PEDESTAL, -1, links).astype(np.int64)
    T_link = np.stack([s.T_link_shape for s in shapes]).astype(float)
    contact = np.zeros(len(shapes), dtype=bool)
    contact[list(arm.contact_shapes)] = True
    pairs = np.column_stack(arm.self_pairs).astype(np.int64)
    C = np.ascontiguousarray(dh_link_constants(arm.kinematics.model))
    T_base = np.ascontiguousarray(arm.kinematics.T_world_base, dtype=float)
    out = (C, T_base, frame, T_link, *arm.primitives, links >= 1, contact, pairs)
    _ARM_ARRAYS[arm] = out
    return out


_ARM_ARRAYS: weakref.WeakKeyDictionary[ArmCollisionModel, tuple[NDArray, ...]] = (
    weakref.WeakKeyDictionary()
)
_NO_OTHER = (np.zeros((0, 4, 4)), *primitive_arrays(()))
_SHORT = 8
"""Batches up to this long are looked through in Python after the kernel."""


class BatchedCheck:
    """Fast validity of one scene (built with it, frozen with it)."""

    def __init__(self, scene: CheckedScene) -> None:
        self.scene = scene
        arm, other = scene.arm, scene.other
        self._arm = _arm_arrays(arm)
        # The kernel poses only the moving shapes against the other arm; the still ones
        # (base, pedestal) meet it, or not, whatever the configuration: decided here.
        self._still_hit = False
        if other is not None and scene.q_other is not None:
            self._still_hit = arm.still_hits_arm(other, scene.q_other)
            T_other = np.array(other.pose(scene.q_other))
            self._other = (T_other, *other.primitives)
        else:
            self._other = _NO_OTHER
        self._T = np.empty((len(arm.shapes), 4, 4))
        self._T_flange = np.empty((4, 4))
        names = list(scene.part_poses)
        poses = [scene.part_poses[n] for n in names]
        bounds = [scene.shapes[n].bound for n in names]
        self._part_names = names
        self._parts = (
            np.array([T[:3, :3] for T in poses]).reshape(-1, 3, 3),
            np.array([T[:3, 3] for T in poses]).reshape(-1, 3),
            np.array(
                [T[:3, :3] @ b.centre + T[:3, 3] for b, T in zip(bounds, poses, strict=True)]
            ).reshape(-1, 3),
            np.array([b.radius_m for b in bounds]),
            np.array([n in scene.touching for n in names], dtype=bool),
            np.cumsum([0] + [len(b.planes) for b in bounds]).astype(np.int64),
            np.vstack([b.planes for b in bounds]) if bounds else np.zeros((0, 4)),
            np.cumsum([0] + [len(b.corners) for b in bounds]).astype(np.int64),
            np.vstack([b.corners for b in bounds]) if bounds else np.zeros((0, 3)),
        )
        carried = scene.carried
        if carried is not None:
            b = carried.shape.bound
            self._carried = (
                True, scene.T_flange_part, b.planes, b.corners, b.hull, b.centre, b.radius_m,
            )  # fmt: skip
        else:
            self._carried = (False, np.eye(4), np.zeros((0, 4)), np.zeros((0, 3)),
                             np.zeros((0, 3)), np.zeros(3), 0.0)  # fmt: skip
        self._limits = (
            bool(scene.carried_free),
            float(arm.margin_m),
            float(arm.floor_z),
            float(scene.floor_z),
        )
        self._req = coal.CollisionRequest()
        self._req.enable_contact = False
        self._res = coal.CollisionResult()
        self.exact_pairs = 0

    @cached_property
    def _other_tf(self) -> list[coal.Transform3s]:
        """The other arm's shapes' coal transforms (for the exact test of a pair)."""
        return [transform3s(T) for T in self._other[0]]

    @cached_property
    def _part_tf(self) -> list[coal.Transform3s]:
        return [transform3s(self.scene.part_poses[n]) for n in self._part_names]

    @cached_property
    def _part_models(self) -> list[coal.CollisionGeometry]:
        return [self.scene.shapes[n].model for n in self._part_names]

    def first_invalid(self, qs: NDArray[np.float64], order: NDArray[np.int64]) -> int:
        """The first entry of ``order`` whose configuration qs[entry] is in collision,
        or -1 when all are free. qs: (n, 6) float; order: (m,) int indices into qs."""
        if self._still_hit:
            return 0 if len(order) else -1
        n = len(qs)
        status = np.zeros(n, dtype=np.int8)
        unsure = np.zeros((n, K.MAX_UNSURE, 3), dtype=np.int64)
        n_unsure = np.zeros(n, dtype=np.int64)
        done = K.check_configs(
            np.ascontiguousarray(qs, dtype=float), np.asarray(order, dtype=np.int64),
            self._arm, self._other, self._parts, self._carried, self._limits, status,
            unsure, n_unsure,
        )  # fmt: skip
        # Only the configurations not decided free are looked at again, in order (found
        # with numpy in a long batch; one by one in a short one, where that is cheaper).
        examined = order[:done]
        if done > _SHORT:
            steps = np.flatnonzero(status[examined] != K.FREE).tolist()
        else:
            steps = [k for k, i in enumerate(examined.tolist()) if status[i] != K.FREE]
        for step in steps:
            i = int(examined[step])
            if status[i] == K.HIT:
                return step
            if self._unsure_hits(qs[i], unsure[i], int(n_unsure[i])):
                return step
        return -1

    def _unsure_hits(self, q: NDArray[np.float64], pairs: NDArray[np.int64], count: int) -> bool:
        """The exact test of the pairs the bounds left open (all of them: count -1)."""
        if count < 0:
            return not self.scene.exact_valid(q)
        scene, arm = self.scene, self.scene.arm
        other_geoms = [] if scene.other is None else scene.other.geoms
        C, T_base, frame, T_link = self._arm[:4]
        shape_poses(q, C, T_base, frame, T_link, self._T, self._T_flange)
        tfs: dict[int, coal.Transform3s] = {}

        def moving(a: int) -> tuple[coal.CollisionGeometry, coal.Transform3s]:
            tf = tfs.get(a)
            if tf is None:
                tf = tfs[a] = transform3s(self._T[a])
            return arm.geoms[a], tf

        tf_part = None
        for kind, a, b in pairs[:count].tolist():
            margin = arm.margin_m
            if kind == K.SELF:
                (g1, t1), (g2, t2) = moving(a), moving(b)
                margin = 0.0
            elif kind == K.OTHER:
                g1, t1 = moving(a)
                g2, t2 = other_geoms[b], self._other_tf[b]
            elif kind in (K.PART, K.TOUCH):
                g1, t1 = moving(a)
                g2, t2 = self._part_models[b], self._part_tf[b]
            else:
                assert scene.carried is not None
                if tf_part is None:
                    tf_part = transform3s(self._T_flange @ scene.T_flange_part)
                g1, t1 = scene.carried.shape.model, tf_part
                if kind == K.CARRIED_ARM:
                    g2, t2 = moving(a)
                elif kind == K.CARRIED_FIXED:
                    g2, t2 = moving(a)
                    margin = scene.margin_m
                elif kind == K.CARRIED_OTHER:
                    g2, t2 = other_geoms[b], self._other_tf[b]
                    margin = scene.margin_m
                else:
                    g2, t2 = self._part_models[b], self._part_tf[b]
                    margin = scene.margin_m
            self.exact_pairs += 1
            self._req.security_margin = margin
            self._res.clear()
            if coal.collide(g1, t1, g2, t2, self._req, self._res):
                return True
        return False
