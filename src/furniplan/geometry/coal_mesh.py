"""Mesh helpers for collision checking: trimesh → coal BVH, erosion, volumes, winding numbers.

Everything here is a pure function of a mesh; ``CollisionWorld`` and ``analyse_contacts``
combine them.
"""

from __future__ import annotations

import coal
import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.optimize import nnls

from furniplan.geometry.id_memo import IdMemo

# A part's mesh is built into a hierarchy by the contacts, the sequence planner's
# worlds (one per resting pose), the grasp searches and the arms' scenes: once is enough.
_BVHS: IdMemo[coal.BVHModelOBBRSS] = IdMemo(256)
_ERODED: IdMemo[trimesh.Trimesh] = IdMemo(256)


def bvh(mesh: trimesh.Trimesh) -> coal.BVHModelOBBRSS:
    """A coal OBBRSS bounding-volume hierarchy over the triangles of ``mesh`` (its own
    frame), built once per mesh (shared: never modify it)."""
    key = (id(mesh), len(mesh.vertices), len(mesh.faces))
    model = _BVHS.get(key, (mesh,))
    if model is None:
        model = _build_bvh(mesh)
        _BVHS.put(key, (mesh,), model)
    return model


def _build_bvh(mesh: trimesh.Trimesh) -> coal.BVHModelOBBRSS:
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(mesh.faces), len(mesh.vertices))
    model.addVertices(np.ascontiguousarray(mesh.vertices, dtype=np.float64))
    model.addTriangles(np.ascontiguousarray(mesh.faces, dtype=np.int64))
    model.endModel()
    return model


def transform3s(T: NDArray[np.float64]) -> coal.Transform3s:
    """The coal transform of the (4, 4) pose ``T``."""
    return coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def eroded(mesh: trimesh.Trimesh, depth_m: float) -> trimesh.Trimesh:
    """``mesh`` with every face moved at least ``depth_m`` inwards (``_eroded``), made
    once per mesh and depth (shared: never modify it)."""
    key = (id(mesh), len(mesh.vertices), len(mesh.faces), depth_m)
    out = _ERODED.get(key, (mesh,))
    if out is None:
        out = _eroded(mesh, depth_m)
        _ERODED.put(key, (mesh,), out)
    return out


def _eroded(mesh: trimesh.Trimesh, depth_m: float) -> trimesh.Trimesh:
    """``mesh`` with every face moved at least ``depth_m`` inwards (an inward surface offset).

    Each vertex moves by the least-squares displacement ``d`` with ``n_f · d = -depth_m`` for
    the unit normals ``n_f`` of its faces: exact where at most three distinct planes meet
    (boxes, panels, prisms). At saddle vertices (convex and concave edges meeting) and on
    finely curved surfaces that can leave a face short; where one moves less than 0.9 of
    ``depth_m``, ``d`` is instead the shortest displacement with ``n_f · d <= -depth_m`` for
    every face (least-distance programming, via NNLS). Faces at vertices that would move more
    than ten times ``depth_m``, or cannot move inwards at all (fins thinner than the offset),
    are dropped. Every vertex of a kept face lies at least ``0.9 * depth_m`` behind the face's
    original plane. Vertices are merged first so every vertex sees all its faces.
    Features thinner than ``2 * depth_m`` invert; furniture has none at the depths used here.
    """
    m = mesh.copy()
    m.merge_vertices()
    # Slivers (booleans leave some) have arbitrary normals: they must not push vertices.
    valid = m.area_faces > 1e-9 * max(float(m.area), 1e-300)
    normals = np.where(valid[:, None], m.face_normals, 0.0)
    outer = normals[:, :, None] * normals[:, None, :]  # (f, 3, 3)
    M = np.zeros((len(m.vertices), 3, 3))
    b = np.zeros((len(m.vertices), 3))
    for corner in range(3):
        np.add.at(M, m.faces[:, corner], outer)
        np.add.at(b, m.faces[:, corner], normals)
    # Repeated normals (many triangles of one plane) make M rank deficient: pseudo-inverse.
    d = -depth_m * np.einsum("nij,nj->ni", np.linalg.pinv(M, rcond=1e-6, hermitian=True), b)

    corners = m.faces.reshape(-1)
    corner_normals = np.repeat(normals, 3, axis=0)
    moved = np.einsum("ci,ci->c", corner_normals, d[corners])
    short_corner = np.repeat(valid, 3) & (moved > -0.9 * depth_m)
    if short_corner.any():
        short = np.unique(corners[short_corner])
        use = np.repeat(valid, 3) & np.isin(corners, short)
        order = np.argsort(corners[use], kind="stable")
        owner, N_all = corners[use][order], corner_normals[use][order]
        bounds = np.searchsorted(owner, short, side="left"), np.searchsorted(owner, short, "right")
        for v, lo, hi in zip(short, *bounds, strict=True):
            d[v] = _least_distance(np.unique(np.round(N_all[lo:hi], 9), axis=0), depth_m)
    # A vertex that cannot move inwards (opposite faces meet: a fin thinner than the offset,
    # which booleans of touching solids leave) or must move far is on a feature the offset
    # erases: its faces are dropped rather than turned inside out.
    thin = ~np.isfinite(d).all(axis=1) | (np.linalg.norm(d, axis=1) > 10.0 * depth_m)
    keep = ~thin[m.faces].any(axis=1)
    return trimesh.Trimesh(
        np.where(thin[:, None], m.vertices, m.vertices + d), m.faces[keep], process=False
    )


def dilated(mesh: trimesh.Trimesh, depth_m: float) -> trimesh.Trimesh:
    """``mesh`` with every face moved at least ``depth_m`` outwards (see ``eroded``)."""
    inside_out = mesh.copy()
    inside_out.invert()
    grown = _eroded(inside_out, depth_m)
    grown.invert()
    return grown


def _least_distance(N: NDArray[np.float64], depth_m: float) -> NDArray[np.float64]:
    """The shortest (3,) ``d`` with ``N @ d <= -depth_m`` (Lawson and Hanson's LDP by NNLS).

    N: (k, 3) unit normals. Returns NaNs when no such ``d`` exists.
    """
    G, h = -N, np.full(len(N), depth_m)  # G d >= h
    E = np.vstack([G.T, h[None, :]])
    f = np.zeros(4)
    f[3] = 1.0
    u, _ = nnls(E, f)
    r = E @ u - f
    if abs(r[3]) < 1e-12:
        return np.full(3, np.nan)
    return np.asarray(-r[:3] / r[3])


def as_volume(mesh: trimesh.Trimesh) -> tuple[trimesh.Trimesh, str]:
    """A closed, consistently wound version of ``mesh`` and how it was obtained.

    Returns ``(mesh, "mesh")`` when it already is a volume, ``(repaired, "repaired mesh")`` when
    merging vertices, fixing winding and filling holes makes it one, else
    ``(convex hull, "convex hull")``, which contains the original surface.
    """
    if mesh.is_volume:
        return mesh, "mesh"
    m = mesh.copy()
    m.merge_vertices()
    m.update_faces(m.nondegenerate_faces())
    m.update_faces(m.unique_faces())
    m.remove_unreferenced_vertices()
    trimesh.repair.fix_normals(m)
    trimesh.repair.fill_holes(m)
    if m.is_volume:
        return m, "repaired mesh"
    return mesh.convex_hull, "convex hull"


def winding_numbers(
    points: NDArray[np.float64], triangles: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Generalised winding numbers of ``points`` with respect to a triangle surface.

    points: (p, 3) float. triangles: (f, 3, 3) float, outward wound.
    Returns (p,) float: about 1 inside a closed surface, 0 outside, and a graded value for
    surfaces with holes (Jacobson et al. 2013), from the solid angle of each triangle
    (Van Oosterom and Strackee 1983).
    """
    a = triangles[None, :, 0, :] - points[:, None, :]
    b = triangles[None, :, 1, :] - points[:, None, :]
    c = triangles[None, :, 2, :] - points[:, None, :]
    la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
    det = np.einsum("pfi,pfi->pf", a, np.cross(b, c))
    dots = (
        la * lb * lc
        + np.einsum("pfi,pfi->pf", a, b) * lc
        + np.einsum("pfi,pfi->pf", b, c) * la
        + np.einsum("pfi,pfi->pf", c, a) * lb
    )
    return np.arctan2(det, dots).sum(axis=1) / (2.0 * np.pi)
