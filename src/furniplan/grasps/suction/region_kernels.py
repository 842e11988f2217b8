"""A face region's point tests, compiled: whether points lie in any of its
triangles, and their distance to its boundary's nearest segment. Each computes
what the numpy forms in ``face_regions`` did, operation for operation, so the
answers are the same to the bit; a point stops at the first triangle holding it
instead of being tested against them all. And the widest disc's radius: the
largest distance from a grid point on the face to its boundary, a point's
distances stopping once it cannot raise the maximum."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def in_triangles(p, tri):  # pragma: no cover - compiled
    """(m,) whether each (m, 2) point lies in any of the (t, 3, 2) triangles (within
    1e-12 of its area, on the triangle's side of each edge)."""
    out = np.zeros(len(p), dtype=np.bool_)
    t = len(tri)
    sign = np.empty(t)
    eps = np.empty(t)
    for k in range(t):
        area = (tri[k, 1, 0] - tri[k, 0, 0]) * (tri[k, 2, 1] - tri[k, 0, 1]) - (
            tri[k, 1, 1] - tri[k, 0, 1]
        ) * (tri[k, 2, 0] - tri[k, 0, 0])
        sign[k] = 1.0 if area >= 0.0 else -1.0
        eps[k] = -1e-12 * abs(area)
    for i in range(len(p)):
        x, y = p[i, 0], p[i, 1]
        for k in range(t):
            inside = True
            for e in range(3):
                ax, ay = tri[k, e, 0], tri[k, e, 1]
                bx, by = tri[k, (e + 1) % 3, 0], tri[k, (e + 1) % 3, 1]
                if not sign[k] * ((bx - ax) * (y - ay) - (by - ay) * (x - ax)) >= eps[k]:
                    inside = False
                    break
            if inside:
                out[i] = True
                break
    return out


@njit(cache=True)
def nearest_segment(p, seg):  # pragma: no cover - compiled
    """(m,) distance from each (m, 2) point to the nearest of the (s, 2, 2) segments
    (inf when there are none)."""
    out = np.full(len(p), np.inf)
    for j in range(len(seg)):
        ax, ay = seg[j, 0, 0], seg[j, 0, 1]
        dx, dy = seg[j, 1, 0] - ax, seg[j, 1, 1] - ay
        dd = max(dx * dx + dy * dy, 1e-300)
        for i in range(len(p)):
            rx, ry = p[i, 0] - ax, p[i, 1] - ay
            t = min(max((rx * dx + ry * dy) / dd, 0.0), 1.0)
            ex, ey = rx - t * dx, ry - t * dy
            d = np.sqrt(ex * ex + ey * ey)
            if d < out[i]:
                out[i] = d
    return out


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
