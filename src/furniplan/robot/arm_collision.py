"""The collision model of one UR arm with its tool, and its queries.

Each link is a few capsules and cylinders sized to the real arm (see
``ArmModel.sizes``), posed by forward kinematics. Link 0 is the fixed base
housing; the arm's pedestal, a cylinder from the floor up to the base, is a
static shape of the arm too. Queries, all with coal:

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
from dataclasses import dataclass

import coal
import numpy as np
from numpy.typing import ArrayLike, NDArray

from furniplan.config import Tolerances
from furniplan.motion import primitives as P
from furniplan.motion.kernels import max_displacement, shape_poses
from furniplan.robot.arm import ArmModel
from furniplan.robot.kinematics import ArmKinematics, _dh_constant
from furniplan.robot.tool import Tool

MeshPose = tuple[coal.CollisionGeometry, NDArray[np.float64]]
"""A caller's obstacle: a coal geometry and its (4, 4) pose in the world."""

PEDESTAL = -1
"""Link index of the pedestal (static, below link 0)."""

_FLANGE_THICKNESS_M = 0.01


@dataclass(frozen=True, eq=False)
class LinkShape:
    """One primitive of the arm, its axis along its local z.

    name: e.g. "forearm_tube".
    link: 0..6 (DH frame it moves with), or ``PEDESTAL``.
    kind: "capsule", "cylinder" or "box".
    radius_m, half_length_m: the primitive's size (a capsule's half length is
        that of its segment, without the caps). A box has radius_m the
        half-diagonal of its x-y section and half_length_m its z half extent
        (a cylinder about its local z axis that holds it).
    T_link_shape: (4, 4) float, the primitive's frame in the link (DH) frame,
        or in the world for the pedestal.
    half_extents: (3,) float, a box's half sizes along its local axes.
    """

    name: str
    link: int
    kind: str
    radius_m: float
    half_length_m: float
    T_link_shape: NDArray[np.float64]
    half_extents: NDArray[np.float64] | None = None

    @property
    def bounding_radius_m(self) -> float:
        """Radius of a sphere about the shape's centre that holds it."""
        if self.kind == "box":
            assert self.half_extents is not None
            return float(np.linalg.norm(self.half_extents))
        if self.kind == "capsule":
            return self.half_length_m + self.radius_m
        return float(np.hypot(self.half_length_m, self.radius_m))

    def geometry(self) -> coal.CollisionGeometry:
        if self.kind == "box":
            assert self.half_extents is not None
            return coal.Box(*(2.0 * np.asarray(self.half_extents, dtype=float)))
        if self.kind == "capsule":
            return coal.Capsule(self.radius_m, 2.0 * self.half_length_m)
        return coal.Cylinder(self.radius_m, 2.0 * self.half_length_m)


def _segment(
    name: str, link: int, kind: str, radius: float, p0: ArrayLike, p1: ArrayLike
) -> LinkShape:
    """A primitive whose axis runs from p0 to p1 (link frame, metres)."""
    p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    z = axis / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = 0.5 * (p0 + p1)
    return LinkShape(name, link, kind, radius, 0.5 * length, T)


def arm_shapes(m: ArmModel, tool: Tool) -> tuple[LinkShape, ...]:
    """The arm's primitives (links 0..6 and the tool), in DH link frames."""
    s = m.sizes
    so = s.shoulder_offset
    fo = so + s.elbow_offset
    r_wr = s.wrist_radius
    shapes = [
        _segment("base", 0, "cylinder", s.base_radius, (0, 0, 0), (0, 0, 0.5 * m.d1)),
        # DH frame 1: y1 is the base's z axis, z1 the shoulder (joint 2) axis.
        _segment(
            "shoulder",
            1,
            "cylinder",
            s.shoulder_radius,
            (0, -0.5 * m.d1, 0),
            (0, s.shoulder_radius, 0),
        ),
        _segment(
            "shoulder_joint",
            1,
            "cylinder",
            s.shoulder_radius,
            (0, 0, 0),
            (0, 0, so + s.upper_arm_radius),
        ),
        # DH frame 2 sits at the elbow; the shoulder is at +|a2| along x2.
        _segment(
            "upper_arm_tube", 2, "capsule", s.upper_arm_radius, (abs(m.a2), 0, so), (0, 0, so)
        ),
        _segment(
            "elbow_joint",
            2,
            "cylinder",
            s.elbow_radius,
            (0, 0, fo - s.forearm_radius),
            (0, 0, so + s.upper_arm_radius),
        ),
        # DH frame 3 sits on the wrist 1 axis; the elbow is at +|a3| along x3.
        _segment("forearm_tube", 3, "capsule", s.forearm_radius, (abs(m.a3), 0, fo), (0, 0, fo)),
        _segment("wrist1_joint", 3, "cylinder", r_wr, (0, 0, fo - r_wr), (0, 0, m.d4 + r_wr)),
        _segment("wrist2_joint", 4, "cylinder", r_wr, (0, 0, 0), (0, 0, m.d5 + r_wr)),
        _segment(
            "wrist3_joint", 5, "cylinder", r_wr, (0, 0, -r_wr), (0, 0, m.d6 - _FLANGE_THICKNESS_M)
        ),
        _segment("flange", 6, "cylinder", 0.7 * r_wr, (0, 0, -_FLANGE_THICKNESS_M), (0, 0, 0)),
    ]
    # The tool's primitives are given in the flange frame, which is DH frame 6.
    for ts in tool.collision_shapes():
        T = np.asarray(ts.T_flange_shape, dtype=float)
        if ts.kind == "box":
            h = np.asarray(ts.half_extents_m, dtype=float)
            shapes.append(
                LinkShape(ts.name, 6, "box", float(np.hypot(h[0], h[1])), float(h[2]), T, h)
            )
        else:
            shapes.append(LinkShape(ts.name, 6, ts.kind, ts.radius_m, ts.half_length_m, T))
    return tuple(shapes)


_KIND = {"capsule": P.CAPSULE, "cylinder": P.CYLINDER, "box": P.BOX}


def primitive_arrays(shapes: Sequence[LinkShape]) -> tuple[NDArray, ...]:
    """The kernels' view of primitives (``motion/primitives.py``): per shape its kind,
    half length, radius, box half extents, and its bounding capsule (half length,
    radius; a sphere for a box)."""
    kind = np.array([_KIND[s.kind] for s in shapes], dtype=np.int64)
    half = np.array([s.half_length_m for s in shapes], dtype=float)
    radius = np.array([s.radius_m for s in shapes], dtype=float)
    box = np.array(
        [np.zeros(3) if s.half_extents is None else s.half_extents for s in shapes], dtype=float
    )
    is_box = kind == P.BOX
    cap_half = np.where(is_box, 0.0, half)
    cap_r = np.where(is_box, np.linalg.norm(box.reshape(-1, 3), axis=1), radius)
    return kind, half, radius, box.reshape(-1, 3), cap_half, cap_r


def pedestal_shape(T_world_base: NDArray[np.float64], radius_m: float, floor_z: float) -> LinkShape:
    """The pedestal under a base: a world-frame cylinder from the floor to the base."""
    top = T_world_base[:3, 3]
    bottom = np.array([top[0], top[1], floor_z])
    return _segment("pedestal", PEDESTAL, "cylinder", radius_m, bottom, top)


class ArmCollisionModel:
    """Collision queries for one arm mounted in the world.

    Stateful: it keeps the shapes' coal transforms of the last configuration
    queried, and counts queries (``checks``) and narrow-phase shape tests
    (``pair_tests``).
    """

    def __init__(
        self,
        kinematics: ArmKinematics,
        tool: Tool,
        *,
        pedestal_radius_m: float | None = None,
        floor_z: float = 0.0,
        margin_m: float = 0.0,
        name: str = "arm",
    ) -> None:
        self.kinematics = kinematics
        self.tool = tool
        self.floor_z = float(floor_z)
        self.margin_m = float(margin_m)
        self.name = name
        moving = arm_shapes(kinematics.model, tool)
        static: list[LinkShape] = []
        base_height = kinematics.T_world_base[2, 3] - floor_z
        if pedestal_radius_m is not None and base_height > 1e-6:
            static.append(pedestal_shape(kinematics.T_world_base, pedestal_radius_m, floor_z))
        self.shapes: tuple[LinkShape, ...] = moving + tuple(static)

        n = len(self.shapes)
        self._links = np.array([s.link for s in self.shapes])
        self._geoms = [s.geometry() for s in self.shapes]
        self._T_link_shape = np.stack([s.T_link_shape for s in self.shapes])
        self._bound = np.array([s.bounding_radius_m for s in self.shapes])
        self._radius = np.array([s.radius_m for s in self.shapes])
        self._half = np.array([s.half_length_m for s in self.shapes])
        self._capsule = np.array([s.kind == "capsule" for s in self.shapes])
        self._box = np.array([s.kind == "box" for s in self.shapes])
        self._half_extents = np.array(
            [np.zeros(3) if s.half_extents is None else s.half_extents for s in self.shapes]
        )
        self._static = self._links <= 0
        self._dynamic_idx = np.flatnonzero(~self._static)
        # The tool's contact shapes (the cup, or the two pads) may touch the part held.
        contact = set(tool.contact_shapes)
        self._contact = np.array(
            [i for i, s in enumerate(self.shapes) if s.name in contact], dtype=np.intp
        )
        self._transforms = [coal.Transform3s() for _ in range(n)]
        self._T_world_shape = np.zeros((n, 4, 4))
        # The posing kernel's arrays (of the same kinds as the batched check's, so that
        # both calls share one compiled signature): DH constants, base, each shape's DH
        # frame (-1: fixed in the world, the pedestal) and pose in it.
        self._pose_arrays = (
            np.ascontiguousarray(_dh_constant(kinematics.model)),
            np.ascontiguousarray(kinematics.T_world_base, dtype=float),
            np.where(self._links == PEDESTAL, -1, self._links).astype(np.int64),
            np.stack([s.T_link_shape for s in self.shapes]).astype(float),
        )
        self._flange_pose = np.empty((4, 4))
        self._dynamic_list = self._dynamic_idx.tolist()
        self._dynamic_no_contact = self._dynamic_idx[~np.isin(self._dynamic_idx, self._contact)]
        self._q_key = b""
        self.pose(np.zeros(6))
        for i in np.flatnonzero(self._static).tolist():
            self._transforms[i].setRotation(self._T_world_shape[i, :3, :3])
            self._transforms[i].setTranslation(self._T_world_shape[i, :3, 3])

        # Self-collision pairs: links two or more apart; the pedestal against links 2..6.
        li, lj = np.triu_indices(n, k=1)
        a, b = self._links[li], self._links[lj]
        ped = (a == PEDESTAL) | (b == PEDESTAL)
        other = np.where(a == PEDESTAL, b, a)
        keep = np.where(ped, other >= 2, np.abs(a - b) >= 2)
        self._self_pairs = (li[keep], lj[keep])

        self._radius_per_joint = self._joint_radii()
        frame = np.where(self._links == PEDESTAL, -1, self._links).astype(np.int64)
        *_, cap_half, cap_r = primitive_arrays(self.shapes)
        self._reach_arrays = (
            np.ascontiguousarray(_dh_constant(kinematics.model)),
            np.ascontiguousarray(kinematics.T_world_base, dtype=float),
            np.where(self._links >= 1, frame, -1),
            self._T_link_shape,
            cap_half,
            cap_r,
            np.ascontiguousarray(kinematics.T_flange_tcp, dtype=float),
        )
        self._req = coal.CollisionRequest()
        self._res = coal.CollisionResult()
        self._dreq = coal.DistanceRequest()
        self._dres = coal.DistanceResult()
        # Posed obstacles by (id of geometry, pose bytes): (geometry, world bounding
        # sphere centre and radius, coal transform); see ``_posed``.
        self._mesh_cache: dict[
            tuple[int, bytes],
            tuple[coal.CollisionGeometry, NDArray[np.float64], float, coal.Transform3s],
        ] = {}
        self.checks = 0
        self.pair_tests = 0
        self.flange_shape = next(i for i, sh in enumerate(self.shapes) if sh.name == "flange")
        """Index of the flange's shape."""
        self.bounding_radii = self._bound.copy()
        """(n_shapes,) each shape's ``bounding_radius_m``."""
        self.bounding_radii.setflags(write=False)
        self.primitives = primitive_arrays(self.shapes)
        """``primitive_arrays`` of the shapes (not to be written: the kernels take them)."""
        # still_hits_arm's answers by the other arm and its configuration: the shapes
        # of both models are fixed when they are made.
        self._still: dict[tuple[int, bytes], tuple[ArmCollisionModel, bool]] = {}

    # -- posing ---------------------------------------------------------------

    def pose(self, q: ArrayLike) -> NDArray[np.float64]:
        """Pose every shape at configuration q: (6,). Returns (n_shapes, 4, 4) world poses."""
        q = np.array(q, dtype=np.float64)  # a contiguous, writable copy for the kernel
        key = q.tobytes()
        if key == self._q_key:
            return self._T_world_shape
        T = np.empty((len(self.shapes), 4, 4))
        shape_poses(q, *self._pose_arrays, T, self._flange_pose)
        self._T_world_shape = T
        for i in self._dynamic_list:
            tf = self._transforms[i]
            tf.setRotation(T[i, :3, :3])
            tf.setTranslation(T[i, :3, 3])
        self._q_key = key
        return T

    @property
    def geoms(self) -> list[coal.CollisionGeometry]:
        """The coal geometry of each shape, in ``shapes`` order."""
        return self._geoms

    @property
    def transforms(self) -> list[coal.Transform3s]:
        """Each shape's coal transform at the configuration last posed."""
        return self._transforms

    @property
    def self_pairs(self) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """Shape index pairs tested for self-collision."""
        return self._self_pairs

    @property
    def contact_shapes(self) -> tuple[int, ...]:
        """Indices of the tool's shapes that touch the part it holds (the cup)."""
        return tuple(self._contact.tolist())

    def reset_counters(self) -> None:
        self.checks = 0
        self.pair_tests = 0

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
            tf_list = [_transform(T_mesh) for _, T_mesh in meshes]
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

    def fixed_obstacles(self) -> list[MeshPose]:
        """The arm's base housing and pedestal as (coal geometry, T_world_shape):
        obstacles for parts and for the other arm's carried part."""
        T_world_base = self.kinematics.T_world_base
        out: list[MeshPose] = []
        for k in np.flatnonzero(self._static).tolist():
            T = self._T_link_shape[k]
            if self._links[k] == 0:
                T = T_world_base @ T
            out.append((self._geoms[k], T.copy()))
        return out

    # -- motion resolution -----------------------------------------------------

    def max_displacement(
        self, q_a: ArrayLike, q_b: ArrayLike, extra_radius_m: float = 0.0
    ) -> float:
        """Upper bound, metres, on the path length of any point of the arm (and of
        a carried part) along the straight joint-space segment q_a -> q_b.

        A point moves at most sum_i |dq_i| R_i, R_i its largest distance from
        joint i's axis during the motion. That distance starts at r_i, measured
        at the segment's end, and changes only through the joints beyond i, by
        at most sum_{j>i} |dq_j| Rmax_j (Rmax: the configuration-independent
        ``joint_radii_m``). The smaller bound of the two ends is returned.

        extra_radius_m: the farthest point of a carried part from the TCP.
        """
        qa = np.asarray(q_a, dtype=float)
        qb = np.asarray(q_b, dtype=float)
        shape_r, tcp_r = self._radius_per_joint
        return float(
            max_displacement(qa, qb, float(extra_radius_m), shape_r, tcp_r, *self._reach_arrays)
        )

    def substeps(
        self,
        q_a: ArrayLike,
        q_b: ArrayLike,
        step_m: float = Tolerances().arm_motion_step_m,
        extra_radius_m: float = 0.0,
    ) -> int:
        """Number of equal joint-space steps from q_a to q_b so that no point of
        the arm (and carried part) moves more than ``step_m`` in one step
        (default ``Tolerances.arm_motion_step_m``)."""
        return max(1, int(np.ceil(self.max_displacement(q_a, q_b, extra_radius_m) / step_m)))

    @property
    def joint_radii_m(self) -> NDArray[np.float64]:
        """(6,) float, R_i of ``max_displacement`` for the arm and tool."""
        return self._radius_per_joint[0].copy()

    # -- internals ------------------------------------------------------------

    def _joint_radii(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(R_i over the shapes, R_i to the TCP), each (6,), configuration independent.

        Joint i turns about z_{i-1} through the origin of DH frame i-1. A point of
        link k >= i lies at a_i x_i + sum_{j=i+1..k} (d_j z_{j-1} + a_j x_j) + p_k
        from that origin; the d_i z_{i-1} part runs along the axis and drops out.
        """
        m = self.kinematics.model
        d, a = m.dh_d, m.dh_a
        hop = np.hypot(a, d)
        shape_r = np.zeros(6)
        tcp_r = np.zeros(6)
        tcp_local = float(np.linalg.norm(self.kinematics.T_flange_tcp[:3, 3]))
        for i in range(6):  # joint i + 1
            for s in self.shapes:
                k = s.link
                if k < i + 1:
                    continue
                reach = abs(a[i]) + hop[i + 1 : k].sum()
                reach += np.linalg.norm(s.T_link_shape[:3, 3]) + s.bounding_radius_m
                shape_r[i] = max(shape_r[i], reach)
            tcp_r[i] = abs(a[i]) + hop[i + 1 : 6].sum() + tcp_local
        return shape_r, tcp_r

    def _floor_clearance(self, q: ArrayLike) -> NDArray[np.float64]:
        """Height above the floor of the lowest point of each moving shape, metres."""
        T = self.pose(q)[self._dynamic_idx]
        uz = np.abs(T[:, 2, 2])
        r, h = self._radius[self._dynamic_idx], self._half[self._dynamic_idx]
        side = np.where(self._capsule[self._dynamic_idx], r, r * np.sqrt(np.maximum(0, 1 - uz**2)))
        low = T[:, 2, 3] - h * uz - side
        box = self._box[self._dynamic_idx]
        if box.any():
            # A box's lowest point: centre z minus sum_k |R[2, k]| h_k.
            hk = self._half_extents[self._dynamic_idx][box]
            low[box] = T[box, 2, 3] - np.sum(np.abs(T[box, 2, :3]) * hk, axis=1)
        return low - self.floor_z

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
        """The meshes' bounding spheres in the world, centres (k, 3) and radii (k,), and
        their coal transforms; each kept by geometry and pose (the same obstacles are
        asked about configuration after configuration)."""
        centres = np.empty((len(meshes), 3))
        radii = np.empty(len(meshes))
        tfs = []
        cache = self._mesh_cache
        for k, (geom, T_mesh) in enumerate(meshes):
            T_mesh = np.asarray(T_mesh, dtype=float)
            key = (id(geom), T_mesh.tobytes())
            entry = cache.get(key)
            if entry is None or entry[0] is not geom:
                if geom.aabb_radius < 0.0:
                    geom.computeLocalAABB()
                centre = T_mesh[:3, :3] @ np.array(geom.aabb_center, dtype=float) + T_mesh[:3, 3]
                if len(cache) >= _MESH_CACHE_SIZE:
                    cache.clear()
                entry = cache[key] = (geom, centre, float(geom.aabb_radius), _transform(T_mesh))
            centres[k] = entry[1]
            radii[k] = entry[2]
            tfs.append(entry[3])
        return centres, radii, tfs


_MESH_CACHE_SIZE = 4096


def _transform(T: ArrayLike) -> coal.Transform3s:
    T = np.asarray(T, dtype=float)
    return coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))
