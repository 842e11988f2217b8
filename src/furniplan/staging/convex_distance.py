"""Distances from points to a convex polygon, compiled: what ``geometry.planar.
distance_to_convex`` computes, operation for operation (the same answers to the
bit), without its (n, k, 2) arrays: staging measures thousands of spots per part."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def distance_to_convex(p, poly):  # pragma: no cover - compiled
    """(n,) distance from (n, 2) points to the CCW convex (k, 2) polygon; 0 inside."""
    k = len(poly)
    out = np.empty(len(p))
    for i in range(len(p)):
        outside = False
        best = np.inf
        for e in range(k):
            ax, ay = poly[e, 0], poly[e, 1]
            nxt = (e + 1) % k
            dx, dy = poly[nxt, 0] - ax, poly[nxt, 1] - ay
            rx, ry = p[i, 0] - ax, p[i, 1] - ay
            if dx * ry - dy * rx < 0.0:
                outside = True
            t = min(max((rx * dx + ry * dy) / max(dx * dx + dy * dy, 1e-300), 0.0), 1.0)
            ex, ey = rx - t * dx, ry - t * dy
            best = min(best, np.sqrt(ex * ex + ey * ey))
        out[i] = best if outside else 0.0
    return out
