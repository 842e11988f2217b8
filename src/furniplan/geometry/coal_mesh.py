"""Mesh helpers for collision checking: trimesh → coal BVH, erosion, volumes, winding numbers.

Everything here is a pure function of a mesh; ``CollisionWorld`` and ``analyse_contacts``
combine them.
"""

from __future__ import annotations

import coal
import numpy as np
import trimesh
from numpy.typing import NDArray


def bvh(mesh: trimesh.Trimesh) -> coal.BVHModelOBBRSS:
    """A coal OBBRSS bounding-volume hierarchy over the triangles of ``mesh`` (its own frame)."""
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
    """``mesh`` with every face moved ``depth_m`` inwards (an inward offset of the surface).

    Each vertex moves by the least-squares displacement ``d`` with ``n_f · d = -depth_m`` for
    the unit normals ``n_f`` of its faces: exact where at most three distinct planes meet
    (boxes, panels, prisms), close to it on smooth surfaces. Vertices are merged first so every
    vertex sees all its faces. Features thinner than ``2 * depth_m`` invert; furniture has none
    at the depths used here (a tenth of a millimetre).
    """
    m = mesh.copy()
    m.merge_vertices()
    normals = m.face_normals  # zero rows for degenerate faces: they add nothing below
    outer = normals[:, :, None] * normals[:, None, :]  # (f, 3, 3)
    M = np.zeros((len(m.vertices), 3, 3))
    b = np.zeros((len(m.vertices), 3))
    for corner in range(3):
        np.add.at(M, m.faces[:, corner], outer)
        np.add.at(b, m.faces[:, corner], normals)
    # Repeated normals (many triangles of one plane) make M rank deficient: pseudo-inverse.
    d = -depth_m * np.einsum("nij,nj->ni", np.linalg.pinv(M, rcond=1e-6, hermitian=True), b)
    return trimesh.Trimesh(m.vertices + d, m.faces, process=False)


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
