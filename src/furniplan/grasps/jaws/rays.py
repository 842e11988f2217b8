"""Rays against a part's mesh for the jaw grasp search: the nearest and the
farthest hit ahead of each origin (``ray_hits``: trimesh's ray caster, its
per-ray r-tree queries made as one bulk query); the pads' short segments
have their own compiled test (``segment_kernel``)."""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import NDArray
from trimesh import grouping, intersections, util
from trimesh import triangles as triangles_mod
from trimesh.constants import tol
from trimesh.ray.ray_triangle import ray_bounds

Hits = tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]


def first_hits(
    mesh: trimesh.Trimesh,
    origins: NDArray[np.float64],
    dirs: NDArray[np.float64],
    max_ahead: float | None = None,
) -> Hits:
    """(hit, ray, triangle) of each ray's nearest hit ahead of its origin (the
    triangle a ray starts on is not a hit); with ``max_ahead``, of those at most that
    far ahead (along ``dirs`` as given), a ray whose nearest hit lies farther having
    none (a short segment asks the mesh's r-tree for far fewer triangles)."""
    return first_and_last_hits(mesh, origins, dirs, max_ahead)[0]


def first_and_last_hits(
    mesh: trimesh.Trimesh,
    origins: NDArray[np.float64],
    dirs: NDArray[np.float64],
    max_ahead: float | None = None,
) -> tuple[Hits, ...]:
    """``first_hits``, and the same for each ray's farthest hit."""
    hit, ray, tri = ray_hits(mesh, origins, dirs, max_ahead)
    if not len(ray):
        none = np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        return none, none
    ahead = np.einsum("ij,ij->i", hit - origins[ray], dirs[ray])
    keep = ahead > 1e-7 * max(float(mesh.scale), 1e-9)
    if max_ahead is not None:
        keep &= ahead <= max_ahead
    hit, ray, tri, ahead = hit[keep], ray[keep], tri[keep], ahead[keep]
    out = []
    for key in (ahead, -ahead):
        order = np.lexsort((key, ray))
        first = order[np.r_[True, ray[order][1:] != ray[order][:-1]]] if len(order) else order
        out.append((hit[first], ray[first], tri[first]))
    return tuple(out)


def ray_hits(
    mesh: trimesh.Trimesh,
    origins: NDArray[np.float64],
    dirs: NDArray[np.float64],
    max_ahead: float | None = None,
) -> Hits:
    """(hit, ray, triangle) of every hit of each ray (origins, dirs: (m, 3)), as
    ``mesh.ray.intersects_location(..., multiple_hits=True)`` gives them, in the same
    order: the same candidates in the same order (``_candidates``), then trimesh's
    own arithmetic on each. With ``max_ahead``, the candidates are those whose boxes
    meet the segment that far along each ray: every hit in it is among them."""
    origins = np.asarray(origins, dtype=np.float64)
    dirs = np.asarray(dirs, dtype=np.float64)
    tris = mesh.triangles
    tri, ray = _candidates(mesh, origins, dirs, max_ahead)
    empty = np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    if not len(tri):
        return empty
    # From here as trimesh's ray_triangle_id and intersects_id.
    candidates = tris[tri]
    location, valid = intersections.planes_lines(
        plane_origins=candidates[:, 0, :],
        plane_normals=mesh.face_normals[tri],
        line_origins=origins[ray],
        line_directions=dirs[ray],
    )
    if not valid.any():
        return empty
    bary = triangles_mod.points_to_barycentric(candidates[valid], location)
    inside = (bary > -tol.zero).all(axis=1) & (bary < (1 + tol.zero)).all(axis=1)
    tri, ray, location = tri[valid][inside], ray[valid][inside], location[inside]
    forward = util.diagonal_dot(location - origins[ray], dirs[ray]) > -1e-6
    tri, ray, location = tri[forward], ray[forward], location[forward]
    if not len(tri):
        return empty
    unique = grouping.unique_rows(np.column_stack((location, ray)))[0]
    return location[unique], ray[unique], tri[unique]


def _candidates(
    mesh: trimesh.Trimesh,
    origins: NDArray[np.float64],
    dirs: NDArray[np.float64],
    max_ahead: float | None,
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(triangle, ray): trimesh's ``ray_triangle_candidates`` (the triangles whose
    boxes meet each ray's box in the mesh's r-tree, in the tree's order), asked of the
    tree in one bulk query instead of one query a ray; with ``max_ahead``, each ray's
    box is that of its segment (padded as trimesh pads a ray's)."""
    tree = mesh.triangles_tree
    if max_ahead is None:
        boxes = ray_bounds(origins, dirs, bounds=tree.bounds)
    else:
        ends = origins + max_ahead * dirs
        pad = 1e-5  # ray_bounds's buffer_dist
        boxes = np.hstack([np.minimum(origins, ends) - pad, np.maximum(origins, ends) + pad])
    tri, counts = tree.intersection_v(boxes[:, :3], boxes[:, 3:])
    ray = np.repeat(np.arange(len(origins)), np.asarray(counts, dtype=np.int64))
    return np.asarray(tri, dtype=np.int64), ray
