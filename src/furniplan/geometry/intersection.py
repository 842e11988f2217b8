"""The interpenetration two parts already have in the model: its depth, normal and volume."""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.geometry.coal_mesh import as_volume
from furniplan.geometry.part import Part


def intersection(pa: Part, pb: Part) -> tuple[float, NDArray[np.float64], float, str]:
    """Depth (m), unit normal (3,), volume (m³) of the two parts' intersection, and a note.

    The depth is that of the deepest piece of the intersection: its least width, over its
    convex hull's face normals (where a convex solid's width is smallest), unless
    4 × volume / surface area (twice a thin slab's thickness, about the width of a rod or a
    cube) is below half that width: then the piece is a thin L-shaped or curved sliver whose
    hull overstates its depth, and that value is used. The normal is the least-width
    direction.
    """
    inter, note = intersection_solid(pa, pb)
    with np.errstate(invalid="ignore", divide="ignore"):  # empty results have no centroid
        volume = float(inter.volume) if len(inter.faces) else 0.0
    if volume <= 0.0:
        return 0.0, np.zeros(3), 0.0, note
    best_depth, best_normal = 0.0, np.zeros(3)
    with np.errstate(invalid="ignore", divide="ignore"):
        for piece in inter.split(only_watertight=False):
            if len(piece.vertices) < 4 or abs(piece.volume) <= 0.0:
                continue
            width, normal = _min_width(np.asarray(piece.vertices))
            # A thin L-shaped sliver has a thick hull; 4·V/S is twice a thin slab's thickness
            # (about the width for rods and cubes), so far below the width it marks a sliver.
            sliver = 4.0 * abs(float(piece.volume)) / float(piece.area)
            depth = sliver if sliver < 0.5 * width else width
            if depth > best_depth:
                best_depth, best_normal = depth, normal
    return best_depth, best_normal, volume, note


def intersection_solid(pa: Part, pb: Part) -> tuple[trimesh.Trimesh, str]:
    """The solid the two parts share at their poses (world frame, metres; no faces when
    none), and a note when it had to be estimated (a repaired mesh, convex hulls)."""
    vol_a, how_a = as_volume(pa.world_mesh)
    vol_b, how_b = as_volume(pb.world_mesh)
    replaced = sorted({how_a, how_b} - {"mesh"})
    note = f"estimated with a {replaced[0]}" if replaced else ""
    try:
        inter = trimesh.boolean.intersection([vol_a, vol_b], engine="manifold")
    except (ValueError, RuntimeError):
        inter = trimesh.boolean.intersection(
            [vol_a.convex_hull, vol_b.convex_hull], engine="manifold"
        )
        note = "estimated with convex hulls"
    return inter, note


def _min_width(points: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
    """Smallest width of the (k, 3) points and its direction, over their hull's face normals."""
    try:
        hull = trimesh.convex.convex_hull(points)
        directions = np.asarray(hull.face_normals)
    except Exception:  # noqa: BLE001 - degenerate (flat) point sets: use the principal axes
        directions = np.linalg.svd(points - points.mean(axis=0))[2]
    widths = np.ptp(points @ directions.T, axis=0)
    k = int(np.argmin(widths))
    return float(widths[k]), directions[k]
