"""The collision data of parts as the arm checks see them: each part's shape in its
own frame, and a part carried by an arm's tool."""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.geometry.assembly import Assembly
from furniplan.geometry.coal_mesh import bvh
from furniplan.motion.convex_bound import ConvexBound, convex_bound


@dataclass(frozen=True, eq=False)
class PartShape:
    """A part's collision data in its own frame.

    model: coal BVH of the mesh. hull: (h, 3) float, convex hull vertices.
    centre: (3,) float, bounding-sphere centre; radius_m its radius.
    bound: the conservative convex bound the fast checks use.
    """

    name: str
    model: coal.BVHModelOBBRSS
    hull: NDArray[np.float64]
    centre: NDArray[np.float64]
    radius_m: float
    bound: ConvexBound


def part_shapes(assembly: Assembly) -> dict[str, PartShape]:
    """Collision data of every part (built once per plan)."""
    out = {}
    for p in assembly.parts:
        b = convex_bound(p.mesh)
        out[p.name] = PartShape(p.name, bvh(p.mesh), b.hull, b.centre, b.radius_m, b)
    return out


@dataclass(frozen=True, eq=False)
class Carried:
    """A part held by the moving arm's cup. T_tcp_part: (4, 4) float."""

    shape: PartShape
    T_tcp_part: NDArray[np.float64]


def box_shape(name: str, half_extents_m: NDArray[np.float64]) -> PartShape:
    """Collision data of a fixed box (a rack's wall), centred on its own frame."""
    mesh = trimesh.creation.box(extents=2.0 * np.asarray(half_extents_m, dtype=float))
    b = convex_bound(mesh)
    return PartShape(name, bvh(mesh), b.hull, b.centre, b.radius_m, b)
