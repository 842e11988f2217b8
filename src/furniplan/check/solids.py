"""The sequence checker's solids: each part as its own coal BVH and a closed manifold
for exact booleans, and the geometric tests on them (coal hits, intersection
thickness, poses sampled along a path).

Built apart from the planner's collision code on purpose (``furniplan.check``).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import coal
import manifold3d
import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from furniplan.geometry.part import Part

_MIN_PIECE_VOLUME_M3 = 1.0e-13
"""Intersection pieces below this volume are boolean round-off, not contact."""


@dataclass(frozen=True, eq=False)
class Solid:
    """What the checker needs of one part, in the part frame.

    bvh: coal mesh of the part surface.
    manifold: closed solid for booleans (the convex hull when the mesh is open).
    hull_vertices: (h, 3) float, convex-hull vertices, metres.
    centre: (3,) float, bounding-box centre; radius: largest vertex distance from it.
    from_hull: whether ``manifold`` is the convex hull.
    """

    bvh: coal.BVHModelOBBRSS
    manifold: manifold3d.Manifold
    hull_vertices: NDArray[np.float64]
    centre: NDArray[np.float64]
    radius: float
    from_hull: bool


_SOLIDS: weakref.WeakKeyDictionary[Part, Solid] = weakref.WeakKeyDictionary()


def _bvh(mesh: trimesh.Trimesh) -> coal.BVHModelOBBRSS:
    vertices = coal.StdVec_Vec3s()
    vertices.extend(list(np.asarray(mesh.vertices, dtype=np.float64)))
    triangles = coal.StdVec_Triangle()
    triangles.extend([coal.Triangle(int(a), int(b), int(c)) for a, b, c in mesh.faces])
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(mesh.faces), len(mesh.vertices))
    bvh.addSubModel(vertices, triangles)
    bvh.endModel()
    return bvh


def _manifold(mesh: trimesh.Trimesh) -> manifold3d.Manifold:
    try:
        m = manifold3d.Manifold(
            manifold3d.Mesh64(
                vert_properties=np.asarray(mesh.vertices, dtype=np.float64),
                tri_verts=np.asarray(mesh.faces, dtype=np.uint32),
            )
        )
    except Exception as err:  # manifold3d >= 4 raises where 3.x set a status
        raise ValueError(f"not a closed manifold: {err}") from None
    if m.status() != manifold3d.Error.NoError or m.is_empty():
        raise ValueError(f"not a closed manifold: {m.status()}")
    return m


def solid_of(part: Part) -> Solid:
    cached = _SOLIDS.get(part)
    if cached is not None:
        return cached
    mesh = part.mesh
    hull = mesh.convex_hull
    closed = mesh.copy()
    closed.merge_vertices()
    from_hull = False
    try:
        manifold = _manifold(closed)
    except ValueError:
        manifold, from_hull = _manifold(hull), True
    bounds = np.asarray(mesh.bounds, dtype=float)
    centre = bounds.mean(axis=0)
    radius = float(np.linalg.norm(np.asarray(mesh.vertices) - centre, axis=1).max())
    solid = Solid(
        bvh=_bvh(mesh),
        manifold=manifold,
        hull_vertices=np.asarray(hull.vertices, dtype=float),
        centre=centre,
        radius=radius,
        from_hull=from_hull,
    )
    _SOLIDS[part] = solid
    return solid


def coal_pose(T: NDArray[np.float64]) -> coal.Transform3s:
    return coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def coal_hit(a: Solid, Ta: NDArray, b: Solid, Tb: NDArray, margin_m: float) -> bool:
    """coal's verdict: do the surfaces come within ``margin_m`` (negative: sink deeper)?"""
    request = coal.CollisionRequest()
    request.security_margin = margin_m
    result = coal.CollisionResult()
    return bool(coal.collide(a.bvh, coal_pose(Ta), b.bvh, coal_pose(Tb), request, result))


def placed(solid: Solid, T: NDArray[np.float64]) -> manifold3d.Manifold:
    return solid.manifold.transform(np.ascontiguousarray(T[:3, :4]))


def thickness_m(m: manifold3d.Manifold) -> float:
    """Largest ``2 V / S`` over the pieces of ``m``; 0 for an empty or zero-volume set."""
    if m.is_empty() or m.volume() < _MIN_PIECE_VOLUME_M3:
        return 0.0
    best = 0.0
    for piece in m.decompose():
        volume, area = piece.volume(), piece.surface_area()
        if volume >= _MIN_PIECE_VOLUME_M3 and area > 0.0:
            best = max(best, 2.0 * volume / area)
    return best


def enters_box(
    solid: Solid,
    T: NDArray[np.float64],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    tol_m: float,
) -> bool:
    """Whether the part at pose ``T`` reaches more than ``tol_m`` into the solid box
    ``lo``..``hi`` (coal, the part's own mesh: a part beside the box, past a plane
    slanted to its faces, may have bounds that overlap it)."""
    half = 0.5 * (hi - lo) - tol_m
    if np.any(half <= 0.0):
        return False
    box = coal.Box(*(2.0 * half))
    at = np.eye(4)
    at[:3, 3] = 0.5 * (lo + hi)
    result = coal.CollisionResult()
    return bool(coal.collide(solid.bvh, coal_pose(T), box, coal_pose(at),
                             coal.CollisionRequest(), result))  # fmt: skip


def world_aabb(solid: Solid, T: NDArray[np.float64]) -> NDArray[np.float64]:
    """(2, 3) float, axis-aligned bounds of the part at pose ``T``."""
    p = solid.hull_vertices @ T[:3, :3].T + T[:3, 3]
    return np.array([p.min(axis=0), p.max(axis=0)])


def rotation_ok(T: NDArray[np.float64]) -> bool:
    R = T[:3, :3]
    return (
        bool(np.allclose(R @ R.T, np.eye(3), atol=1e-6))
        and abs(np.linalg.det(R) - 1.0) < 1e-6
        and bool(np.allclose(T[3], [0.0, 0.0, 0.0, 1.0]))
    )


def sample_path(
    poses: NDArray[np.float64], radius_m: float, step_m: float
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Poses along ``poses`` (k, 4, 4) so no point within ``radius_m`` moves more than ``step_m``.

    Translation is linear and rotation slerps between consecutive poses (the
    ``RemovalPath`` contract). Returns the samples (m, 4, 4), including every
    given pose, and for each sample the index of the segment it lies on (m,).
    """
    samples = [poses[0]]
    segment = [0]
    for k in range(len(poses) - 1):
        T0, T1 = poses[k], poses[k + 1]
        R0 = T0[:3, :3]
        w = Rotation.from_matrix(R0.T @ T1[:3, :3]).as_rotvec()
        move = float(np.linalg.norm(T1[:3, 3] - T0[:3, 3]) + np.linalg.norm(w) * radius_m)
        n = max(1, int(np.ceil(move / step_m)))
        for s in np.arange(1, n + 1) / n:
            T = np.eye(4)
            T[:3, :3] = R0 @ Rotation.from_rotvec(s * w).as_matrix()
            T[:3, 3] = (1.0 - s) * T0[:3, 3] + s * T1[:3, 3]
            samples.append(T)
            segment.append(k)
    return np.array(samples), np.array(segment, dtype=np.int64)


def sphere_near_boxes(
    centres: NDArray[np.float64], radius: float, boxes: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """(m, o) whether sphere j (centres (m, 3)) reaches box i (boxes (o, 2, 3))."""
    nearest = np.clip(centres[:, None, :], boxes[None, :, 0, :], boxes[None, :, 1, :])
    return np.linalg.norm(centres[:, None, :] - nearest, axis=2) <= radius + 1e-9
