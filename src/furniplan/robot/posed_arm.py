"""One UR arm with its tool mounted in the world: its shapes, posed by forward
kinematics at a configuration, and the bound on how far they move along a
joint-space segment (``max_displacement``, ``substeps``).

``ArmCollisionModel`` (``arm_collision.py``) asks its collision queries of it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
from numpy.typing import ArrayLike, NDArray

from furniplan.config import Tolerances
from furniplan.motion.pose_kernels import shape_poses
from furniplan.motion.reach_kernels import max_displacement
from furniplan.robot.kinematics import ArmKinematics, dh_link_constants
from furniplan.robot.link_shapes import (
    PEDESTAL,
    LinkShape,
    arm_shapes,
    obstacle_shape,
    pedestal_shape,
    primitive_arrays,
)
from furniplan.robot.mesh_poses import MeshPose, MeshPoseCache
from furniplan.robot.tool import Tool


@dataclass(frozen=True)
class Surroundings:
    """What stands around an arm: its pedestal (a cylinder of that radius from the
    floor up to the base; None: none), the floor's height, and the cell's fixed
    obstacles as boxes (T_world_box (4, 4), half extents (3,))."""

    pedestal_radius_m: float | None = None
    floor_z: float = 0.0
    obstacles: tuple[tuple[NDArray[np.float64], NDArray[np.float64]], ...] = ()


class PosedArm:
    """One arm's shapes and their poses at the configuration last posed.

    Stateful: it keeps the shapes' coal transforms of the last configuration
    posed, and the counters and buffers of the queries asked of it.
    """

    def __init__(
        self,
        kinematics: ArmKinematics,
        tool: Tool,
        *,
        around: Surroundings = Surroundings(),  # noqa: B008 - frozen, safe as a default
        margin_m: float = 0.0,
        name: str = "arm",
    ) -> None:
        self.kinematics = kinematics
        self.tool = tool
        self.floor_z = float(around.floor_z)
        self.margin_m = float(margin_m)
        self.name = name
        obstacles = around.obstacles
        self.shapes: tuple[LinkShape, ...] = _mounted_shapes(
            kinematics, tool, around.pedestal_radius_m, around.floor_z
        ) + tuple(obstacle_shape(T, h) for T, h in obstacles)
        self._shape_arrays()
        self._posing_arrays()
        self._self_pairs = _self_pairs(self._links, len(obstacles))
        self._radius_per_joint = _joint_radii(self.shapes, kinematics)
        frame = np.where(self._links == PEDESTAL, -1, self._links).astype(np.int64)
        *_, cap_half, cap_r = primitive_arrays(self.shapes)
        self._reach_arrays = (
            np.ascontiguousarray(dh_link_constants(kinematics.model)),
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
        self._meshes = MeshPoseCache()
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
        self._still: dict[tuple[int, bytes], tuple[PosedArm, bool]] = {}

    def _shape_arrays(self) -> None:
        """Per shape: its link, coal geometry, size and kind; which are static, and
        which are the tool's contact shapes."""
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
        contact = set(self.tool.contact_shapes)
        self._contact = np.array(
            [i for i, s in enumerate(self.shapes) if s.name in contact], dtype=np.intp
        )
        self._dynamic_no_contact = self._dynamic_idx[~np.isin(self._dynamic_idx, self._contact)]

    def _posing_arrays(self) -> None:
        """The shapes' coal transforms and the posing kernel's arrays; poses the arm
        at zero, which sets the static shapes' transforms for good."""
        n = len(self.shapes)
        self._transforms = [coal.Transform3s() for _ in range(n)]
        self._T_world_shape = np.zeros((n, 4, 4))
        # The posing kernel's arrays (of the same kinds as the batched check's, so that
        # both calls share one compiled signature): DH constants, base, each shape's DH
        # frame (-1: fixed in the world, the pedestal) and pose in it.
        self._pose_arrays = (
            np.ascontiguousarray(dh_link_constants(self.kinematics.model)),
            np.ascontiguousarray(self.kinematics.T_world_base, dtype=float),
            np.where(self._links == PEDESTAL, -1, self._links).astype(np.int64),
            np.stack([s.T_link_shape for s in self.shapes]).astype(float),
        )
        self._flange_pose = np.empty((4, 4))
        self._dynamic_list = self._dynamic_idx.tolist()
        self._q_key = b""
        self.pose(np.zeros(6))
        for i in np.flatnonzero(self._static).tolist():
            self._transforms[i].setRotation(self._T_world_shape[i, :3, :3])
            self._transforms[i].setTranslation(self._T_world_shape[i, :3, 3])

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

    @property
    def displacement_arrays(self) -> tuple[NDArray[Any], ...]:
        """What the compiled ``max_displacement`` takes after the two configurations
        and the carried part's radius, for kernels that bound steps in a loop."""
        return (*self._radius_per_joint, *self._reach_arrays)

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


def _mounted_shapes(
    kinematics: ArmKinematics, tool: Tool, pedestal_radius_m: float | None, floor_z: float
) -> tuple[LinkShape, ...]:
    """The arm's moving shapes, then its pedestal if it stands on one."""
    moving = arm_shapes(kinematics.model, tool)
    static: list[LinkShape] = []
    base_height = kinematics.T_world_base[2, 3] - floor_z
    if pedestal_radius_m is not None and base_height > 1e-6:
        static.append(pedestal_shape(kinematics.T_world_base, pedestal_radius_m, floor_z))
    return moving + tuple(static)


def _self_pairs(
    links: NDArray[np.int64], n_obstacles: int = 0
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Self-collision pairs: links two or more apart; the pedestal against links 2..6;
    the cell's obstacles (the last ``n_obstacles`` shapes) against links 1..6."""
    li, lj = np.triu_indices(len(links), k=1)
    a, b = links[li], links[lj]
    ped = (a == PEDESTAL) | (b == PEDESTAL)
    other = np.where(a == PEDESTAL, b, a)
    keep = np.where(ped, other >= 2, np.abs(a - b) >= 2)
    if n_obstacles:
        first = len(links) - n_obstacles
        obstacle = (li >= first) | (lj >= first)
        keep = np.where(obstacle, other >= 1, keep)
    return li[keep], lj[keep]


def _joint_radii(
    shapes: tuple[LinkShape, ...], kinematics: ArmKinematics
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(R_i over the shapes, R_i to the TCP), each (6,), configuration independent.

    Joint i turns about z_{i-1} through the origin of DH frame i-1. A point of
    link k >= i lies at a_i x_i + sum_{j=i+1..k} (d_j z_{j-1} + a_j x_j) + p_k
    from that origin; the d_i z_{i-1} part runs along the axis and drops out.
    """
    m = kinematics.model
    d, a = m.dh_d, m.dh_a
    hop = np.hypot(a, d)
    shape_r = np.zeros(6)
    tcp_r = np.zeros(6)
    tcp_local = float(np.linalg.norm(kinematics.T_flange_tcp[:3, 3]))
    for i in range(6):  # joint i + 1
        for s in shapes:
            k = s.link
            if k < i + 1:
                continue
            reach = abs(a[i]) + hop[i + 1 : k].sum()
            reach += np.linalg.norm(s.T_link_shape[:3, 3]) + s.bounding_radius_m
            shape_r[i] = max(shape_r[i], reach)
        tcp_r[i] = abs(a[i]) + hop[i + 1 : 6].sum() + tcp_local
    return shape_r, tcp_r
