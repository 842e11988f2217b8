"""The fast validity test of an ``ArmScene``: many configurations per call.

The numba kernels (``motion/kernels.py``) pose the arm for each configuration
and clear every pair they can with conservative bounds: capsules holding the
arm's primitives, convex bounds of the parts. The few pairs they cannot clear
are decided here by the exact coal test on the real shapes, the same call the
exact mode makes. So a configuration called free is free on the real meshes,
and one called in collision is in collision there.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import coal
import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.coal_mesh import transform3s
from furniplan.motion import kernels as K
from furniplan.robot.arm_collision import PEDESTAL, ArmCollisionModel, primitive_arrays
from furniplan.robot.kinematics import _dh_constant

if TYPE_CHECKING:
    from furniplan.assembly.scene import ArmScene


def _arm_arrays(arm: ArmCollisionModel) -> tuple[NDArray, ...]:
    """The kernel's view of one arm: DH constants, base, and per primitive its frame,
    pose in that frame, shape, whether it moves and whether it is a tool contact
    shape; and the self-collision pairs."""
    shapes = arm.shapes
    links = np.array([s.link for s in shapes])
    frame = np.where(links == PEDESTAL, -1, links).astype(np.int64)
    T_link = np.stack([s.T_link_shape for s in shapes]).astype(float)
    contact = np.zeros(len(shapes), dtype=bool)
    contact[list(arm.contact_shapes)] = True
    pairs = np.column_stack(arm.self_pairs).astype(np.int64)
    C = np.ascontiguousarray(_dh_constant(arm.kinematics.model))
    T_base = np.ascontiguousarray(arm.kinematics.T_world_base, dtype=float)
    return (C, T_base, frame, T_link, *primitive_arrays(shapes), links >= 1, contact, pairs)


class BatchedCheck:
    """Fast validity of one scene (built with it, frozen with it)."""

    def __init__(self, scene: ArmScene) -> None:
        self.scene = scene
        arm, other = scene.arm, scene.other
        self._arm = _arm_arrays(arm)
        if other is not None and scene.q_other is not None:
            T_other = np.array(other.pose(scene.q_other))
            self._other = (T_other, *primitive_arrays(other.shapes))
        else:
            self._other = (np.zeros((0, 4, 4)), *primitive_arrays(()))
        names = list(scene.part_poses)
        poses = [scene.part_poses[n] for n in names]
        bounds = [scene.shapes[n].bound for n in names]
        self._part_names = names
        self._part_tf = [transform3s(T) for T in poses]
        self._part_models = [scene.shapes[n].model for n in names]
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

    def first_invalid(self, qs: NDArray[np.float64], order: NDArray[np.int64]) -> int:
        """The first entry of ``order`` whose configuration qs[entry] is in collision,
        or -1 when all are free. qs: (n, 6) float; order: (m,) int indices into qs."""
        n = len(qs)
        status = np.zeros(n, dtype=np.int8)
        unsure = np.zeros((n, K.MAX_UNSURE, 3), dtype=np.int64)
        n_unsure = np.zeros(n, dtype=np.int64)
        done = K.check_configs(
            np.ascontiguousarray(qs, dtype=float), np.asarray(order, dtype=np.int64),
            self._arm, self._other, self._parts, self._carried, self._limits, status,
            unsure, n_unsure,
        )  # fmt: skip
        for step in range(done):
            i = int(order[step])
            if status[i] == K.HIT:
                return step
            if status[i] == K.UNSURE and self._unsure_hits(qs[i], unsure[i], int(n_unsure[i])):
                return step
        return -1

    def _unsure_hits(self, q: NDArray[np.float64], pairs: NDArray[np.int64], count: int) -> bool:
        """The exact test of the pairs the bounds left open (all of them: count -1)."""
        if count < 0:
            return not self.scene.exact_valid(q)
        scene, arm, other = self.scene, self.scene.arm, self.scene.other
        arm.pose(q)
        T_part = tf_part = None
        for kind, a, b in pairs[:count].tolist():
            if kind == K.SELF:
                g1, t1, g2, t2, margin = (arm.geoms[a], arm.transforms[a], arm.geoms[b],
                                          arm.transforms[b], 0.0)  # fmt: skip
            elif kind == K.OTHER:
                assert other is not None and scene.q_other is not None
                other.pose(scene.q_other)
                g1, t1, g2, t2, margin = (arm.geoms[a], arm.transforms[a], other.geoms[b],
                                          other.transforms[b], arm.margin_m)  # fmt: skip
            elif kind in (K.PART, K.TOUCH):
                g1, t1, g2, t2, margin = (arm.geoms[a], arm.transforms[a], self._part_models[b],
                                          self._part_tf[b], arm.margin_m)  # fmt: skip
            else:
                if tf_part is None:
                    T_part = scene.T_world_carried(q)
                    tf_part = transform3s(T_part)
                assert scene.carried is not None
                g1, t1 = scene.carried.shape.model, tf_part
                margin = scene.margin_m
                if kind == K.CARRIED_ARM:
                    g2, t2, margin = arm.geoms[a], arm.transforms[a], arm.margin_m
                elif kind == K.CARRIED_FIXED:
                    g2, t2 = arm.geoms[a], arm.transforms[a]
                elif kind == K.CARRIED_OTHER:
                    assert other is not None and scene.q_other is not None
                    other.pose(scene.q_other)
                    g2, t2 = other.geoms[b], other.transforms[b]
                else:
                    g2, t2 = self._part_models[b], self._part_tf[b]
            self.exact_pairs += 1
            self._req.security_margin = margin
            self._res.clear()
            if coal.collide(g1, t1, g2, t2, self._req, self._res):
                return True
        return False
