"""The collision data of one part and of one (mover, obstacle) pair, in their own frames.

``Body`` is what ``CollisionWorld`` builds once per part, ``PairModel`` one check of a
moving part against one obstacle; ``inside`` is the box test that gates the containment
check.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
from numpy.typing import NDArray

AABB_SLACK_M = 1.0e-6


@dataclass(frozen=True, eq=False)
class Body:
    """One part's collision data, all in the part frame.

    full: BVH of the mesh (as an obstacle). mover: BVH of the eroded mesh (when moving).
    mover_triangles: (f, 3, 3) of the eroded mesh, for the containment test.
    volume_triangles: (f, 3, 3) of the part as a closed volume, for the containment test.
    hull_vertices: (h, 3) convex hull vertices (or all vertices of a small mesh), for
        bounds and the floor.
    radius_m: largest distance of a surface point from the part-frame origin.
    T_world_part: (4, 4) final pose; tf: the same as a coal transform.
    world_aabb: (2, 3) at the final pose.
    """

    full: coal.BVHModelOBBRSS
    mover: coal.BVHModelOBBRSS
    mover_triangles: NDArray[np.float64]
    volume_triangles: NDArray[np.float64]
    hull_vertices: NDArray[np.float64]
    radius_m: float
    T_world_part: NDArray[np.float64]
    tf: coal.Transform3s
    world_aabb: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class PairModel:
    """One check of a moving part against one obstacle, both in their own part frames.

    mover: BVH of the (eroded) mover; mover_full: the same shape not eroded (for distances);
    mover_triangles: (f, 3, 3) eroded. obstacle, obstacle_triangles: (g, 3, 3), as a volume.
    """

    mover: coal.BVHModelOBBRSS
    mover_full: coal.BVHModelOBBRSS
    mover_triangles: NDArray[np.float64]
    obstacle: coal.BVHModelOBBRSS
    obstacle_triangles: NDArray[np.float64]


def inside(lo: list[float], hi: list[float], lo_out: list[float], hi_out: list[float]) -> bool:
    """Whether the box [lo, hi] lies inside the box [lo_out, hi_out] (corners as 3 floats)."""
    return (
        lo[0] >= lo_out[0] and lo[1] >= lo_out[1] and lo[2] >= lo_out[2]
        and hi[0] <= hi_out[0] and hi[1] <= hi_out[1] and hi[2] <= hi_out[2]
    )  # fmt: skip
