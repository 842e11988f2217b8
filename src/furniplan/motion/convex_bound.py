"""``ConvexBound``: a conservative convex stand-in for one part's mesh.

A part's mesh lies inside its convex hull, and the hull inside the
intersection of any subset of the hull's face planes. So for a point p and
outward unit normals n_k with offsets b_k of such planes,
``max_k (n_k . p - b_k)`` is a lower bound on the distance from p to the mesh
whenever it is positive; the bound is exact where the nearest feature is a
face and smaller (so still safe) near edges and corners. ``corners`` are
points whose convex hull holds the mesh: the hull's own vertices when they are
few, else the corners of its oriented bounding box. Everything is in the
part's own frame, metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import NDArray

MAX_PLANES = 32
"""Planes kept per part: the largest hull faces (with the oriented box's six when
the hull has more), so a bound costs a few dozen dot products."""

MAX_CORNERS = 32
"""Hull vertices kept as corners; a hull with more is stood for by its box's eight."""


@dataclass(frozen=True, eq=False)
class ConvexBound:
    """planes: (k, 4) float, rows (n_x, n_y, n_z, b): outward unit normal n and
    offset b, the part lies where n . p <= b. corners: (v, 3) float, points whose
    hull holds the part. hull: (h, 3) float, every hull vertex (the exact lowest
    point, for the floor). centre: (3,) float and radius_m: a bounding sphere."""

    planes: NDArray[np.float64]
    corners: NDArray[np.float64]
    hull: NDArray[np.float64]
    centre: NDArray[np.float64]
    radius_m: float


def convex_bound(mesh: trimesh.Trimesh) -> ConvexBound:
    """The bound of a mesh in its own frame (built once per part and plan)."""
    hull = mesh.convex_hull
    vertices = np.asarray(hull.vertices, dtype=float)
    box = mesh.bounding_box_oriented
    planes = _hull_planes(hull)
    if len(planes) > MAX_PLANES:
        planes = np.vstack([_box_planes(box), planes[: MAX_PLANES - 6]])
    corners = vertices if len(vertices) <= MAX_CORNERS else np.asarray(box.vertices, float)
    centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    radius = float(np.linalg.norm(vertices - centre, axis=1).max())
    return ConvexBound(planes, corners, vertices, centre, radius)


def _hull_planes(hull: trimesh.Trimesh) -> NDArray[np.float64]:
    """(k, 4) distinct face planes of a convex hull, largest area first."""
    normals = np.asarray(hull.face_normals, dtype=float)
    offsets = np.einsum("ij,ij->i", normals, np.asarray(hull.triangles_center, dtype=float))
    # Coplanar faces share a plane; a plane's offset is made safe by the largest
    # vertex height along its normal (rounding never moves a plane inwards).
    keys = np.round(np.column_stack([normals, offsets]), 6)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    area = np.bincount(inverse.ravel(), weights=np.asarray(hull.area_faces, dtype=float))
    n = normals[first]
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    b = (np.asarray(hull.vertices, dtype=float) @ n.T).max(axis=0)
    order = np.argsort(-area, kind="stable")
    return np.column_stack([n, b])[order]


def _box_planes(box: trimesh.primitives.Box) -> NDArray[np.float64]:
    """(6, 4) face planes of an oriented box."""
    T = np.asarray(box.primitive.transform, dtype=float)
    half = 0.5 * np.asarray(box.primitive.extents, dtype=float)
    rows = []
    for k in range(3):
        axis = T[:3, k]
        centre = float(axis @ T[:3, 3])
        rows.append([*axis, centre + half[k]])
        rows.append([*(-axis), -centre + half[k]])
    return np.array(rows, dtype=float)
