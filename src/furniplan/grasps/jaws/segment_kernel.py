"""The nearest hit of short parallel segments against a few triangles, compiled
(Möller–Trumbore): the jaw search's pads close along one direction, many pad
points against the triangles near them.

The products and sums are those the vectorised numpy form made, in its order
(einsum adds a 3-vector's first and last terms before the middle one; the
matrix product fuses the last two multiply-adds), so the hits are the same to
the bit. A pair is left as soon as one of its tests fails, where numpy had to
finish every pair's arithmetic.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from furniplan.motion.fused import fma


@njit(cache=True)
def segment_first_hits(tris, origins, d, t_max):  # pragma: no cover - compiled
    """(t, triangle) of each ray's nearest hit of ``tris`` (m, 3, 3) from ``origins``
    (k, 3) along ``d`` (3,) within (0, t_max] (t inf and triangle 0 where none)."""
    k, m = origins.shape[0], tris.shape[0]
    best = np.full(k, np.inf)
    which = np.zeros(k, dtype=np.int64)
    d0, d1, d2 = d[0], d[1], d[2]
    for j in range(m):
        a0, a1, a2 = tris[j, 0, 0], tris[j, 0, 1], tris[j, 0, 2]
        e10, e11, e12 = tris[j, 1, 0] - a0, tris[j, 1, 1] - a1, tris[j, 1, 2] - a2
        e20, e21, e22 = tris[j, 2, 0] - a0, tris[j, 2, 1] - a1, tris[j, 2, 2] - a2
        p0 = d1 * e22 - d2 * e21
        p1 = d2 * e20 - d0 * e22
        p2 = d0 * e21 - d1 * e20
        det = (e10 * p0 + e12 * p2) + e11 * p1
        if not abs(det) > 1e-15:
            continue
        inv = 1.0 / det
        for r in range(k):
            t0, t1, t2 = origins[r, 0] - a0, origins[r, 1] - a1, origins[r, 2] - a2
            u = ((t0 * p0 + t2 * p2) + t1 * p1) * inv
            if not u >= -1e-9:
                continue
            q0 = t1 * e12 - t2 * e11
            q1 = t2 * e10 - t0 * e12
            q2 = t0 * e11 - t1 * e10
            v = fma(q2, d2, fma(q0, d0, q1 * d1)) * inv  # type: ignore[call-arg]
            if not (v >= -1e-9 and u + v <= 1.0 + 1e-9):
                continue
            t = ((q0 * e20 + q2 * e22) + q1 * e21) * inv
            if t > 1e-9 and t <= t_max and t < best[r]:
                best[r] = t
                which[r] = j
    return best, which
