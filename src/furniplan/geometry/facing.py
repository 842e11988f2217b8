"""Where two parts' faces face each other: the contact area and normal of a touching pair.

Triangles of the two parts that are antiparallel within 10°, the one within a tolerance of
the other's plane, overlap where one projected onto the other's plane is clipped by it
(Sutherland-Hodgman); their areas add up to the contact area.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import NDArray

# Faces whose normals are within this angle of antiparallel may be in contact.
_FACING_COS = float(np.cos(np.radians(10.0)))
_MAX_PAIR_BLOCK = 4_000_000  # triangle pairs compared at once


@dataclass(frozen=True, eq=False)
class Surface:
    """A part's world-frame triangles (f, 3, 3), their unit normals (f, 3), triangle boxes
    (f, 2, 3) and the part's bounds (2, 3); degenerate triangles left out."""

    triangles: NDArray[np.float64]
    normals: NDArray[np.float64]
    boxes: NDArray[np.float64]
    bounds: NDArray[np.float64]

    @staticmethod
    def of(mesh: trimesh.Trimesh) -> Surface:
        keep = mesh.area_faces > 0.0
        tri = np.asarray(mesh.triangles)[keep]
        boxes = np.stack([tri.min(axis=1), tri.max(axis=1)], axis=1)
        return Surface(tri, np.asarray(mesh.face_normals)[keep], boxes, np.asarray(mesh.bounds))


def facing_area(a: Surface, b: Surface, tol_m: float) -> tuple[float, NDArray[np.float64] | None]:
    """Area (m²) where faces of a and b face each other within ``tol_m``, and a's mean normal.

    Candidate triangle pairs are antiparallel within 10°, with b's triangle within ``tol_m``
    of a's plane; their overlap is measured in a's plane. Returns (0, None) when none face.
    """
    total, normal_sum = 0.0, np.zeros(3)
    for ta, tb, na in _facing_pairs(a, b, tol_m):
        areas = _overlaps_in_plane(ta, tb, na)
        total += float(areas.sum())
        normal_sum += areas @ na
    if total <= 0.0:
        return 0.0, None
    return total, normal_sum


def facing_polygons(
    a: Surface, b: Surface, tol_m: float
) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Where faces of a and b face each other within ``tol_m``: the regions themselves.

    The same triangle pairs as ``facing_area``; per pair whose overlap has an area, the
    overlap as a convex polygon ((k, 3) float, metres, world frame, in a's triangle's
    plane) and that triangle's unit outward normal (3,), pointing from a towards b.
    """
    out: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
    for ta, tb, na in _facing_pairs(a, b, tol_m):
        origin, u, v, a2, b2 = _in_plane(ta, tb, na)
        for k, (tri, poly) in enumerate(zip(a2.tolist(), b2.tolist(), strict=True)):
            clipped = _clipped(tri, poly)
            if len(clipped) >= 3 and _signed_area(clipped) != 0.0:
                xy = np.asarray(clipped)
                out.append((origin[k] + xy[:, :1] * u[k] + xy[:, 1:] * v[k], na[k]))
    return out


def _facing_pairs(
    a: Surface, b: Surface, tol_m: float
) -> Iterator[tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]]:
    """Blocks of facing triangle pairs: (ta, tb, na), (p, 3, 3), (p, 3, 3) and (p, 3) a's
    unit normals; antiparallel within 10°, b's triangle within ``tol_m`` of a's plane."""
    ia = _near_faces(a, b.bounds, tol_m)
    ib = _near_faces(b, a.bounds, tol_m)
    if len(ia) == 0 or len(ib) == 0:
        return
    ta, tb = a.triangles[ia], b.triangles[ib]
    na, nb = a.normals[ia], b.normals[ib]
    block = max(1, _MAX_PAIR_BLOCK // len(ib))
    for start in range(0, len(ia), block):
        sl = slice(start, start + block)
        facing = (na[sl] @ nb.T) < -_FACING_COS
        pi, pj = np.nonzero(facing)
        pi += start
        if len(pi) == 0:
            continue
        # b's triangle within tol of a's plane, and the two triangles' boxes within tol.
        offs = np.einsum("pi,pki->pk", na[pi], tb[pj] - ta[pi][:, :1, :])
        near = np.abs(offs).max(axis=1) <= tol_m
        lo_a, hi_a = a.boxes[ia[pi], 0], a.boxes[ia[pi], 1]
        lo_b, hi_b = b.boxes[ib[pj], 0], b.boxes[ib[pj], 1]
        near &= np.all(lo_a <= hi_b + tol_m, axis=1) & np.all(lo_b <= hi_a + tol_m, axis=1)
        pi, pj = pi[near], pj[near]
        if len(pi):
            yield ta[pi], tb[pj], na[pi]


def _near_faces(surface: Surface, bounds: NDArray[np.float64], tol_m: float) -> NDArray[np.intp]:
    """Indices of the triangles of ``surface`` whose boxes meet ``bounds`` grown by tol."""
    lo, hi = surface.boxes[:, 0], surface.boxes[:, 1]
    hit = np.all(lo <= bounds[1] + tol_m, axis=1) & np.all(hi >= bounds[0] - tol_m, axis=1)
    return np.flatnonzero(hit)


def _overlaps_in_plane(
    ta: NDArray[np.float64], tb: NDArray[np.float64], normals: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Per pair, the area of triangle ``tb`` projected onto ``ta``'s plane, clipped by ``ta``.

    ta, tb: (p, 3, 3) triangles; normals: (p, 3) unit normals of ``ta``. Returns (p,) m².
    """
    a2, b2 = _in_plane(ta, tb, normals)[3:]
    return np.array([_clipped_area(a, b) for a, b in zip(a2.tolist(), b2.tolist(), strict=True)])


def _in_plane(ta: NDArray[np.float64], tb: NDArray[np.float64], normals: NDArray[np.float64]):
    """Both triangles of each pair in ``ta``'s plane: its origin (p, 3) and axes u, v (p, 3),
    and the 2D corners of ``ta`` and of ``tb`` projected, (p, 3, 2) each."""
    u = ta[:, 1] - ta[:, 0]
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(normals, u)
    rel_a, rel_b = ta - ta[:, :1], tb - ta[:, :1]
    a2 = np.stack([np.einsum("pki,pi->pk", rel_a, u), np.einsum("pki,pi->pk", rel_a, v)], axis=2)
    b2 = np.stack([np.einsum("pki,pi->pk", rel_b, u), np.einsum("pki,pi->pk", rel_b, v)], axis=2)
    return ta[:, 0], u, v, a2, b2


def _clipped_area(a2: list[list[float]], poly: list[list[float]]) -> float:
    """Area of the 2D polygon ``poly`` clipped by the triangle ``a2``."""
    clipped = _clipped(a2, poly)
    return abs(_signed_area(clipped)) if len(clipped) >= 3 else 0.0


def _clipped(a2: list[list[float]], poly: list[list[float]]) -> list[list[float]]:
    """The 2D polygon ``poly`` clipped by the triangle ``a2`` (Sutherland-Hodgman); fewer
    than three corners when they do not overlap."""
    if _signed_area(a2) < 0.0:
        a2 = a2[::-1]
    for k in range(3):  # clip by each edge of a (counter-clockwise: inside on the left)
        (x0, y0), (x1, y1) = a2[k], a2[(k + 1) % 3]
        ex, ey = x1 - x0, y1 - y0
        out: list[list[float]] = []
        for m in range(len(poly)):
            p, q = poly[m], poly[(m + 1) % len(poly)]
            sp = ex * (p[1] - y0) - ey * (p[0] - x0)
            sq = ex * (q[1] - y0) - ey * (q[0] - x0)
            if sp >= 0.0:
                out.append(p)
            if (sp >= 0.0) != (sq >= 0.0):
                t = sp / (sp - sq)
                out.append([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])])
        poly = out
        if len(poly) < 3:
            return []
    return poly


def _signed_area(poly: list[list[float]]) -> float:
    s = 0.0
    for k in range(len(poly)):
        (x0, y0), (x1, y1) = poly[k], poly[(k + 1) % len(poly)]
        s += x0 * y1 - x1 * y0
    return 0.5 * s
