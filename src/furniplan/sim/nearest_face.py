"""The face of a mesh nearest a point, and how far it is, in NumPy alone.

The same answer as ``trimesh.proximity.closest_point`` on one point, by the same
arithmetic (Ericson, "Real-Time Collision Detection", ClosestPtPointTriangle, as
``trimesh.triangles.closest_point`` computes it), taken over every face instead of
the faces trimesh's trees let through (the nearest is always among them). The
replay's pick checks need it for every cup, and loading trimesh for it would cost
a replay more than the replay itself.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

_MERGE = 1e-8  # trimesh's ``tol.merge``: distances (squared) this close are one


def nearest_face(
    triangles: NDArray[np.float64], normals: NDArray[np.float64], point: NDArray[np.float64]
) -> tuple[float, int]:
    """(distance, face) of the face of ``triangles`` (m, 3, 3) nearest ``point`` (3,);
    ``normals`` (m, 3): the faces' unit normals, which decide between two faces as
    near, the one the point lies in front of."""
    query = np.broadcast_to(np.asarray(point, dtype=np.float64), (len(triangles), 3))
    close = _closest_points(np.asarray(triangles, dtype=np.float64), query)
    vector = query - close
    squared = np.dot(vector * vector, [1.0, 1.0, 1.0])
    best = squared.argsort()[:2] if len(squared) > 1 else np.array([0, 0])
    two = squared[best]
    face, d2 = int(best[0]), float(two[0])
    if np.ptp(two) < _MERGE and np.all(np.abs(two) > _MERGE):
        # The same point of two faces (an edge or corner): the face it stands before.
        toward = vector[best] / two.reshape(-1, 1) ** 0.5
        pick = int((normals[best] * toward).sum(axis=1).argmax())
        face, d2 = int(best[pick]), float(two[pick])
    return math.sqrt(d2), face


def _closest_points(
    triangles: NDArray[np.float64], points: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(n, 3) the point of each triangle (n, 3, 3) closest to each point (n, 3)."""
    result = np.zeros_like(points)
    remain = np.ones(len(points), dtype=bool)
    ones = [1.0, 1.0, 1.0]
    a, b, c = triangles[:, 0, :], triangles[:, 1, :], triangles[:, 2, :]
    ab, ac, ap = b - a, c - a, points - a
    d1, d2 = np.dot(ab * ap, ones), np.dot(ac * ap, ones)
    is_a = np.logical_and(d1 <= 0.0, d2 <= 0.0)
    result[is_a] = a[is_a]
    remain[is_a] = False
    collapsed = np.all(ab == 0.0, axis=1)  # A and B one point: the segment AC
    if collapsed.any():
        segment = ac[collapsed]
        length_squared = np.sum(segment**2, axis=1)
        factor = np.zeros(len(segment), dtype=np.float64)
        np.divide(np.sum(ap[collapsed] * segment, axis=1), length_squared, out=factor,
                  where=length_squared > 0)  # fmt: skip
        result[collapsed] = a[collapsed] + np.clip(factor, 0, 1)[:, None] * segment
        remain[collapsed] = False
    bp = points - b
    d3, d4 = np.dot(ab * bp, ones), np.dot(ac * bp, ones)
    is_b = (d3 >= 0.0) & (d4 <= d3) & remain
    result[is_b] = b[is_b]
    remain[is_b] = False
    vc = (d1 * d4) - (d3 * d2)
    is_ab = (vc <= 0.0) & (d1 >= 0.0) & (d3 <= 0.0) & remain
    if is_ab.any():
        v = (d1[is_ab] / (d1[is_ab] - d3[is_ab])).reshape((-1, 1))
        result[is_ab] = a[is_ab] + (v * ab[is_ab])
        remain[is_ab] = False
    cp = points - c
    d5, d6 = np.dot(ab * cp, ones), np.dot(ac * cp, ones)
    is_c = (d6 >= 0.0) & (d5 <= d6) & remain
    result[is_c] = c[is_c]
    remain[is_c] = False
    vb = (d5 * d2) - (d1 * d6)
    is_ac = (vb <= 0.0) & (d2 >= 0.0) & (d6 <= 0.0) & remain
    if is_ac.any():
        w = (d2[is_ac] / (d2[is_ac] - d6[is_ac])).reshape((-1, 1))
        result[is_ac] = a[is_ac] + w * ac[is_ac]
        remain[is_ac] = False
    va = (d3 * d6) - (d5 * d4)
    is_bc = (va <= 0.0) & ((d4 - d3) >= 0.0) & ((d5 - d6) >= 0.0) & remain
    if is_bc.any():
        d43 = d4[is_bc] - d3[is_bc]
        w = (d43 / (d43 + (d5[is_bc] - d6[is_bc]))).reshape((-1, 1))
        result[is_bc] = b[is_bc] + w * (c[is_bc] - b[is_bc])
        remain[is_bc] = False
    if remain.any():  # inside the face
        denom = 1.0 / (va[remain] + vb[remain] + vc[remain])
        v = (vb[remain] * denom).reshape((-1, 1))
        w = (vc[remain] * denom).reshape((-1, 1))
        result[remain] = a[remain] + (ab[remain] * v) + (ac[remain] * w)
    return result
