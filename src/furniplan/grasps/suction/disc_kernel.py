"""The widest disc on a flat face, compiled: the largest distance from a grid
point on the face's triangles to its boundary.

Only the maximum over the points is wanted, so a point's distances stop once
one of them is no larger than the best so far: it cannot raise the maximum.
The arithmetic per point and segment is numpy's, so the answer is the same.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def farthest_from_boundary(points, tris, segments):  # pragma: no cover - compiled
    """Over the ``points`` (m, 2) that lie on some triangle (t, 3, 2), the largest
    distance to the nearest of the ``segments`` (s, 2, 2); 0 when none lies on one.
    A triangle of no area holds no point."""
    best = 0.0
    for i in range(points.shape[0]):
        px, py = points[i, 0], points[i, 1]
        if not _on_some(px, py, tris):
            continue
        nearest = np.inf
        for j in range(segments.shape[0]):
            ax, ay = segments[j, 0, 0], segments[j, 0, 1]
            bx, by = segments[j, 1, 0] - ax, segments[j, 1, 1] - ay
            rx, ry = px - ax, py - ay
            u = min(max((rx * bx + ry * by) / max(bx * bx + by * by, 1e-18), 0.0), 1.0)
            dx, dy = rx - u * bx, ry - u * by
            nearest = min(nearest, np.sqrt(dx * dx + dy * dy))
            if nearest <= best:
                break
        best = max(best, nearest)
    return best


@njit(cache=True)
def _on_some(px, py, tris):  # pragma: no cover - compiled
    for k in range(tris.shape[0]):
        ax, ay = tris[k, 0, 0], tris[k, 0, 1]
        e1x, e1y = tris[k, 1, 0] - ax, tris[k, 1, 1] - ay
        e2x, e2y = tris[k, 2, 0] - ax, tris[k, 2, 1] - ay
        det = e1x * e2y - e1y * e2x
        if abs(det) < 1e-18:
            continue
        dx, dy = px - ax, py - ay
        s = (dx * e2y - dy * e2x) / det
        t = (e1x * dy - e1y * dx) / det
        if s >= 0 and t >= 0 and s + t <= 1:
            return True
    return False
