"""The collision primitives of one UR arm with its tool.

Each link is a few capsules and cylinders sized to the real arm (see
``ArmModel.sizes``), in its DH frame. Link 0 is the fixed base housing; the
arm's pedestal, a cylinder from the floor up to the base, is a static shape of
the arm too (link ``PEDESTAL``, posed in the world). ``primitive_arrays`` is
the batched kernels' view of them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from furniplan.geometry.poses import segment_frame
from furniplan.motion import shape_kinds as P
from furniplan.robot.arm import ArmModel
from furniplan.robot.tool import Tool

if TYPE_CHECKING:
    import coal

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
        """The shape as coal collides it (coal loads here: a replay needs none)."""
        import coal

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
    T, length = segment_frame(np.asarray(p0, dtype=float), np.asarray(p1, dtype=float))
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


def obstacle_shape(T_world_box: NDArray[np.float64], half_extents_m: ArrayLike) -> LinkShape:
    """A fixed box of the cell, in the world (posed like the pedestal)."""
    h = np.asarray(half_extents_m, dtype=float).reshape(3)
    T = np.asarray(T_world_box, dtype=float).copy()
    return LinkShape("obstacle", PEDESTAL, "box", float(np.hypot(h[0], h[1])), float(h[2]), T, h)
