"""A planar face of a part as a 2D region on its plane: its coplanar triangles,
true boundary and outline, the candidate points over it and their distance to
its edges."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.id_memo import IdMemo
from furniplan.geometry.part import Part

# Coplanarity accepted when collecting a face's triangles: real meshes are not
# exactly flat, and a cup lip absorbs well under a millimetre.
_COPLANAR_COS = float(np.cos(np.radians(2.0)))


_COPLANAR_M = 5.0e-4


@dataclass(frozen=True, eq=False)
class FaceRegion:
    """A planar face in its own 2D frame (origin at the face centroid).

    basis: (3, 3) rows u, v, n (n the outward normal), part frame.
    triangles: (t, 3, 2) the face's coplanar triangles in (u, v).
    boundary: (s, 2, 2) the region's true boundary segments (outer and holes).
    outline: (k, 2) the face's outer outline.
    """

    basis: NDArray[np.float64]
    origin: NDArray[np.float64]
    triangles: NDArray[np.float64]
    boundary: NDArray[np.float64]
    outline: NDArray[np.float64]

    def to_part(self, uv: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.origin + uv @ self.basis[:2]

    @property
    def extents(self) -> NDArray[np.float64]:
        """(2,) the outline's size along u and v (u along its longest edge)."""
        return np.ptp(self.outline, axis=0)


def face_region(part: Part, index: int, min_width_m: float) -> FaceRegion:
    """The part's planar face ``index`` in a 2D frame on it; with its coplanar
    triangles and true boundary only when its outline is at least ``min_width_m``
    wide both ways (else empty)."""
    region = _remembered(part, index, False)
    if np.ptp(region.outline, axis=0).min() < min_width_m:
        return region
    return _remembered(part, index, True)


# Regions are facts of the mesh: the same for every cup, scene and pose of the part
# (a part lifted clear of the others to see whether a tool picks it is a new part).
_REGIONS: IdMemo[FaceRegion] = IdMemo(4096)


def _remembered(part: Part, index: int, filled: bool) -> FaceRegion:
    objects = (part.mesh, part.planar_faces)
    key = (id(part.mesh), id(part.planar_faces), index, filled)
    region = _REGIONS.get(key, objects)
    if region is None:
        region = _filled(part, index) if filled else _outlined(part, index)
        _REGIONS.put(key, objects, region)
    return region


def _outlined(part: Part, index: int) -> FaceRegion:
    """The face's frame and outline, without its triangles."""
    face = part.planar_faces[index]
    n = face.normal / np.linalg.norm(face.normal)
    outline3 = face.outline
    edges = np.roll(outline3, -1, axis=0) - outline3
    edges -= np.outer(edges @ n, n)
    u = edges[int(np.argmax(np.linalg.norm(edges, axis=1)))]
    u /= np.linalg.norm(u)
    basis = np.array([u, np.cross(n, u), n])
    origin = np.asarray(face.centroid, dtype=float)
    outline = (outline3 - origin) @ basis[:2].T
    return FaceRegion(basis, origin, np.zeros((0, 3, 2)), np.zeros((0, 2, 2)), outline)


def _filled(part: Part, index: int) -> FaceRegion:
    """The face with its coplanar triangles and true boundary."""
    bare = _remembered(part, index, False)
    basis, origin, n = bare.basis, bare.origin, bare.basis[2]
    mesh = part.mesh
    tri = mesh.triangles
    offset = (tri - origin) @ n  # (f, 3) heights above the face plane
    flat = (mesh.face_normals @ n >= _COPLANAR_COS) & (np.abs(offset).max(axis=1) <= _COPLANAR_M)
    tri2 = (tri[flat] - origin) @ basis[:2].T  # (t, 3, 2)
    return FaceRegion(basis, origin, tri2, _true_boundary(tri2), bare.outline)


def _true_boundary(tri2: NDArray[np.float64]) -> NDArray[np.float64]:
    """(s, 2, 2) edges of the triangle set with the region on one side only.

    Edges used by one triangle are candidates; one with coplanar triangles on
    both sides (a T-junction of a non-conforming triangulation) is dropped.
    """
    if len(tri2) == 0:
        return np.zeros((0, 2, 2))
    seg = np.stack([tri2, np.roll(tri2, -1, axis=1)], axis=2).reshape(-1, 2, 2)
    scale = max(float(np.ptp(tri2.reshape(-1, 2), axis=0).max()), 1e-9)
    q = np.round(seg / (1e-7 * scale)).astype(np.int64)
    swap = (q[:, 0, 0] > q[:, 1, 0]) | ((q[:, 0, 0] == q[:, 1, 0]) & (q[:, 0, 1] > q[:, 1, 1]))
    q[swap] = q[swap][:, ::-1]
    _, inverse, counts = np.unique(
        q.reshape(-1, 4), axis=0, return_inverse=True, return_counts=True
    )
    once = seg[counts[inverse.ravel()] == 1]
    if len(once) == 0:
        return once
    d = once[:, 1] - once[:, 0]
    length = np.linalg.norm(d, axis=1, keepdims=True)
    side = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.maximum(length, 1e-300)
    eps = 1e-6 * scale
    inner = np.ones(len(once), dtype=bool)
    for t in (0.25, 0.5, 0.75):
        mid = once[:, 0] + t * d
        inner &= _in_triangles(mid + eps * side, tri2) & _in_triangles(mid - eps * side, tri2)
    return once[~inner]


def region_grid(
    region: FaceRegion, inset: float, extra: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(m, 2) candidate points over the face: a grid over the outline's box, and ``extra``.

    The grid is not inset from the box: the outline need not be the flat
    region's edge (a T-junction splits one flat region into two faces).
    """
    lo, hi = region.outline.min(axis=0), region.outline.max(axis=0)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    step = max(0.5 * inset, float(half.max()) / 12.0, 1e-4)
    # Symmetric about the box centre, so the centre lines of a strip are always sampled.
    axes = [mid[k] + step * np.arange(-(half[k] // step), half[k] // step + 1) for k in range(2)]
    gu, gv = np.meshgrid(*axes, indexing="ij")
    return np.vstack([np.stack([gu.ravel(), gv.ravel()], axis=1), extra])


def region_clearance(region: FaceRegion, uv: NDArray[np.float64]) -> NDArray[np.float64]:
    """(m,) distance from each point to the face's boundary; -1 outside the face."""
    inside = _in_triangles(uv, region.triangles) & _in_polygon(uv, region.outline)
    from furniplan.grasps.suction.region_kernels import nearest_segment

    dist = nearest_segment(_plain(uv), _plain(region.boundary))
    return np.where(inside, dist, -1.0)


def _in_triangles(p: NDArray[np.float64], tri: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(m,) whether each (m, 2) point lies in any of the (t, 3, 2) triangles."""
    from furniplan.grasps.suction.region_kernels import in_triangles

    if len(tri) == 0:
        return np.zeros(len(p), dtype=bool)
    return np.asarray(in_triangles(_plain(p), _plain(tri)))


def _plain(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a`` as the kernels are compiled for: contiguous and writable float64."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    return a if a.flags.writeable else a.copy()


def _in_polygon(p: NDArray[np.float64], poly: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(m,) even-odd test of (m, 2) points against the closed (k, 2) polygon."""
    a, b = poly, np.roll(poly, -1, axis=0)
    px, py = p[:, None, 0], p[:, None, 1]
    crosses = (a[:, 1] > py) != (b[:, 1] > py)
    dy = np.where(b[:, 1] == a[:, 1], 1e-300, b[:, 1] - a[:, 1])
    x_at = a[:, 0] + (py - a[:, 1]) * (b[:, 0] - a[:, 0]) / dy
    return np.asarray((crosses & (px < x_at)).sum(axis=1) % 2 == 1)


_DISC_GRID = 200
"""Grid points along each side of a face where ``widest_disc_m`` measures."""


def widest_disc_m(region: FaceRegion) -> float:
    """Diameter of the widest disc inside the region, free of its edges and holes, to
    within a 200th of its size: twice the largest distance to the true boundary from
    grid points that lie on the face's triangles. 0 for a region without triangles."""
    if not len(region.triangles) or not len(region.boundary):
        return 0.0
    corners = region.triangles.reshape(-1, 2)
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    axes = [np.linspace(lo[k], hi[k], _DISC_GRID) for k in range(2)]
    grid = np.stack(np.meshgrid(*axes), axis=-1).reshape(-1, 2)
    from furniplan.grasps.suction.region_kernels import farthest_from_boundary

    tris = np.ascontiguousarray(region.triangles, dtype=np.float64)
    segments = np.ascontiguousarray(region.boundary, dtype=np.float64)
    return 2.0 * float(farthest_from_boundary(grid, tris, segments))
