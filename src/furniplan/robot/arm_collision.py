"""The collision queries of one UR arm with its tool.

The arm is its primitives (``link_shapes.py``) posed by forward kinematics
(``posed_arm.py``); link 0 is the fixed base housing, and the pedestal a static
shape of the arm too. Queries, all with coal:

- self-collision: links at least two apart in the chain (adjacent links share
  a joint and always touch), and links 2..6 against the arm's own pedestal;
- arm against another arm (its base and pedestal included);
- arm against the floor (closed form for capsules, cylinders and boxes; the base
  link stands on the pedestal and is not tested);
- arm against meshes supplied by the caller as (coal geometry, T_world_mesh);
- clearance: the smallest distance over the same pairs.

Mesh geometries are surfaces (BVH of triangles): a link entirely inside a
closed part without crossing its surface is not reported. Links are wider
than furniture panels, so this does not arise in practice.

``margin_m`` is a clearance every environment query demands (parts, other
arm, floor); negative, it is a penetration depth tolerated (touching is not
a collision). Self-collision uses the shapes as they are, since the UR wrists
run a few millimetres apart by design.
"""

from __future__ import annotations

from collections.abc import Sequence

import coal
import numpy as np
from numpy.typing import ArrayLike, NDArray

from furniplan.motion.floor_kernel import floor_clearance
from furniplan.robot.mesh_poses import MeshPose, coal_transform
from furniplan.robot.posed_arm import PosedArm


class ArmCollisionModel(PosedArm):
    """Collision queries for one arm mounted in the world (``PosedArm``: its shapes
    and their poses).

    Stateful: it keeps the shapes' coal transforms of the last configuration
    queried, and counts queries (``checks``) and narrow-phase shape tests
    (``pair_tests``).
    """

    # -- queries --------------------------------------------------------------

    def self_collides(self, q: ArrayLike) -> bool:
        """Whether two non-adjacent links (or a link and the pedestal) intersect."""
        self.checks += 1
        T = self.pose(q)
        i, j = self._self_pairs
        gap = np.linalg.norm(T[i, :3, 3] - T[j, :3, 3], axis=1) - self._bound[i] - self._bound[j]
        near = gap < 0.0
        self._req.security_margin = 0.0
        return self._any_hit(self, i[near], self, j[near])

    def hits_floor(self, q: ArrayLike) -> bool:
        """Whether a moving link reaches below the floor plus ``margin_m``."""
        self.checks += 1
        return bool(self._floor_clearance(q).min() < self.margin_m)

    def hits_arm(self, q: ArrayLike, other: ArmCollisionModel, q_other: ArrayLike) -> bool:
        """Whether this arm at q and ``other`` at q_other (bases, pedestals too) come
        closer than ``margin_m``."""
        self.checks += 1
        i, j = self._arm_pairs(q, other, q_other, self.margin_m)
        self._req.security_margin = self.margin_m
        return self._any_hit(self, i, other, j)

    def still_hits_arm(self, other: ArmCollisionModel, q_other: ArrayLike) -> bool:
        """Whether this arm's still shapes (base, pedestal) come closer than
        ``margin_m`` to ``other``'s moving ones at q_other: the part of ``hits_arm``
        that is the same at every configuration of this arm."""
        q_other = np.asarray(q_other, dtype=float)
        key = (id(other), q_other.tobytes())
        known = self._still.get(key)
        if known is not None and known[0] is other:
            return known[1]
        gap = self._sphere_gaps(self.pose(np.zeros(6)), other, other.pose(q_other))
        i, j = np.nonzero((gap < self.margin_m) & self._static[:, None] & ~other._static[None, :])
        self._req.security_margin = self.margin_m
        hit = self._any_hit(self, i, other, j)
        self._still[key] = (other, hit)
        return hit

    def hits_meshes(
        self, q: ArrayLike, meshes: Sequence[MeshPose], exclude_tool_contact: bool = False
    ) -> bool:
        """Whether a moving link comes closer than ``margin_m`` to one of ``meshes``.

        exclude_tool_contact: skip the tool's contact shapes (the suction cup, or
            the finger pads) against these meshes: use it for the part the tool
            holds (attached to it), whose faces those shapes press on.
        """
        self.checks += 1
        if not meshes:
            return False
        T = self.pose(q)
        shapes = self._dynamic_no_contact if exclude_tool_contact else self._dynamic_idx
        centres, radii, tfs = self._posed(meshes)
        diff = T[shapes, None, :3, 3] - centres[None, :, :]
        dist = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
        gap = dist - self._bound[shapes][:, None] - radii[None, :]
        si, mj = np.nonzero(gap < self.margin_m)
        if si.size == 0:
            return False
        req, res = self._req, self._res
        req.security_margin = self.margin_m
        for a, b in zip(shapes[si].tolist(), mj.tolist(), strict=True):
            self.pair_tests += 1
            res.clear()
            if coal.collide(self._geoms[a], self._transforms[a], meshes[b][0], tfs[b], req, res):
                return True
        return False

    def in_collision(
        self,
        q: ArrayLike,
        *,
        meshes: Sequence[MeshPose] = (),
        carried: Sequence[MeshPose] = (),
        other: ArmCollisionModel | None = None,
        q_other: ArrayLike | None = None,
    ) -> bool:
        """The full check of one configuration: self, floor, ``meshes`` (placed and
        staged parts), ``carried`` (held by the cup: cup contact allowed) and the
        ``other`` arm at ``q_other``. Cheapest tests first."""
        if self.hits_floor(q) or self.self_collides(q):
            return True
        if other is not None:
            if q_other is None:
                raise ValueError("q_other is required with other")
            if self.hits_arm(q, other, q_other):
                return True
        if carried and self.hits_meshes(q, carried, exclude_tool_contact=True):
            return True
        return self.hits_meshes(q, meshes)

    def colliding_pairs(
        self,
        q: ArrayLike,
        *,
        meshes: Sequence[MeshPose] = (),
        other: ArmCollisionModel | None = None,
        q_other: ArrayLike | None = None,
    ) -> list[tuple[str, str]]:
        """Every colliding pair, named: ("forearm_tube", "mesh 3"), ("tool_cup", "floor"),
        ("wrist2_joint", "other:base"), ("upper_arm_tube", "wrist3_joint"). For messages."""
        self.checks += 1
        self.pose(q)
        out: list[tuple[str, str]] = []
        clear = self._floor_clearance(q)
        for k, idx in enumerate(self._dynamic_idx.tolist()):
            if clear[k] < self.margin_m:
                out.append((self.shapes[idx].name, "floor"))
        i, j = self._self_pairs
        self._req.security_margin = 0.0
        for a, b in zip(i.tolist(), j.tolist(), strict=True):
            if self._hit(self._geoms[a], self._transforms[a], self._geoms[b], self._transforms[b]):
                out.append((self.shapes[a].name, self.shapes[b].name))
        self._req.security_margin = self.margin_m
        if other is not None and q_other is not None:
            i, j = self._arm_pairs(q, other, q_other, np.inf)
            for a, b in zip(i.tolist(), j.tolist(), strict=True):
                if self._hit(
                    self._geoms[a], self._transforms[a], other._geoms[b], other._transforms[b]
                ):
                    out.append((self.shapes[a].name, f"{other.name}:{other.shapes[b].name}"))
        if meshes:
            tf_list = [coal_transform(T_mesh) for _, T_mesh in meshes]
            for a in self._dynamic_idx.tolist():
                for b, (geom, _) in enumerate(meshes):
                    if self._hit(self._geoms[a], self._transforms[a], geom, tf_list[b]):
                        out.append((self.shapes[a].name, f"mesh {b}"))
        return out

    def clearance(
        self,
        q: ArrayLike,
        *,
        meshes: Sequence[MeshPose] = (),
        other: ArmCollisionModel | None = None,
        q_other: ArrayLike | None = None,
        floor: bool = True,
        exclude_tool_contact: bool = False,
    ) -> float:
        """Smallest distance, metres, from the moving links to the floor, ``meshes``
        and the ``other`` arm (negative: penetration depth where coal reports it).
        ``inf`` when nothing is asked for."""
        self.checks += 1
        T = self.pose(q)
        best = float(self._floor_clearance(q).min()) if floor else np.inf
        dreq, dres = self._dreq, self._dres
        shapes = self._dynamic_idx
        if exclude_tool_contact:
            shapes = shapes[~np.isin(shapes, self._contact)]
        if meshes:
            # Nearest bounding spheres first; stop once they are farther than the best.
            lower = self._mesh_gaps(T, shapes, meshes)
            tf_list = self._posed(meshes)[2]
            for flat in np.argsort(lower, axis=None).tolist():
                si, b = divmod(flat, len(meshes))
                if lower[si, b] >= best:
                    break
                a = int(shapes[si])
                self.pair_tests += 1
                dres.clear()
                d = coal.distance(
                    self._geoms[a], self._transforms[a], meshes[b][0], tf_list[b], dreq, dres
                )
                best = min(best, float(d))
        if other is not None and q_other is not None:
            i, j = self._arm_pairs(q, other, q_other, np.inf)
            for a, b in zip(i.tolist(), j.tolist(), strict=True):
                self.pair_tests += 1
                dres.clear()
                d = coal.distance(
                    self._geoms[a],
                    self._transforms[a],
                    other._geoms[b],
                    other._transforms[b],
                    dreq,
                    dres,
                )
                best = min(best, float(d))
        return best

    # -- internals ------------------------------------------------------------

    def _floor_clearance(self, q: ArrayLike) -> NDArray[np.float64]:
        """Height above the floor of the lowest point of each moving shape, metres."""
        sizes = (self._radius, self._half, self._capsule, self._box, self._half_extents)
        return np.asarray(floor_clearance(self.pose(q), self._dynamic_idx, sizes, self.floor_z))

    def _arm_pairs(
        self, q: ArrayLike, other: ArmCollisionModel, q_other: ArrayLike, margin: float
    ) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """Shape pairs (this, other) whose bounding spheres are within ``margin``,
        leaving out static-static pairs."""
        gap = self._sphere_gaps(self.pose(q), other, other.pose(q_other))
        both_static = self._static[:, None] & other._static[None, :]
        i, j = np.nonzero((gap < margin) & ~both_static)
        return i, j

    def _sphere_gaps(
        self, Ta: NDArray[np.float64], other: ArmCollisionModel, Tb: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """(this, other) gaps between the shapes' bounding spheres, posed Ta and Tb."""
        return (
            np.linalg.norm(Ta[:, None, :3, 3] - Tb[None, :, :3, 3], axis=2)
            - self._bound[:, None]
            - other._bound[None, :]
        )

    def _any_hit(
        self,
        A: ArmCollisionModel,
        ia: NDArray[np.intp],
        B: ArmCollisionModel,
        ib: NDArray[np.intp],
    ) -> bool:
        for a, b in zip(ia.tolist(), ib.tolist(), strict=True):
            if self._hit(A._geoms[a], A._transforms[a], B._geoms[b], B._transforms[b]):
                return True
        return False

    def _hit(
        self,
        g1: coal.CollisionGeometry,
        t1: coal.Transform3s,
        g2: coal.CollisionGeometry,
        t2: coal.Transform3s,
    ) -> bool:
        self.pair_tests += 1
        self._res.clear()
        return bool(coal.collide(g1, t1, g2, t2, self._req, self._res))

    def _mesh_gaps(
        self, T: NDArray[np.float64], shapes: NDArray[np.intp], meshes: Sequence[MeshPose]
    ) -> NDArray[np.float64]:
        """(len(shapes), len(meshes)) lower bounds on the shape-mesh distances, from
        bounding spheres (the mesh's from its coal local AABB)."""
        centres, radii, _ = self._posed(meshes)
        diff = T[shapes, None, :3, 3] - centres[None, :, :]
        dist = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
        return dist - self._bound[shapes][:, None] - radii[None, :]

    def _posed(
        self, meshes: Sequence[MeshPose]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], list[coal.Transform3s]]:
        """``MeshPoseCache.posed`` of the arm's cache."""
        return self._meshes.posed(meshes)
