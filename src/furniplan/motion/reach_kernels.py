"""How far an arm's points may move, compiled: the largest distance of its
primitives (and a carried part) from each joint's axis (``axis_reach``) and the
bound on any point's path along a joint segment (``max_displacement``)."""

from __future__ import annotations

import numpy as np
from numba import njit

from furniplan.motion.pose_kernels import pose_frames
from furniplan.motion.primitives import (
    mul4,
)


@njit(cache=True)
def _off_axis(x, y, z, a0, a1, a2):  # pragma: no cover - compiled
    """Distance of the point (x, y, z) from the line through 0 along unit (a0, a1, a2)."""
    along = x * a0 + y * a1 + z * a2
    return np.sqrt(max(x * x + y * y + z * z - along * along, 0.0))


@njit(cache=True)
def axis_reach(
    q, C, T_base, frame, T_link, cap_half, cap_r, T_flange_tcp, extra
):  # pragma: no cover
    """(6,) float: at q (6,), the largest distance from each joint's axis to a point
    of the primitives beyond it (their bounding capsules), or of a carried part
    reaching ``extra`` metres from the TCP."""
    n = len(frame)
    T = np.empty((n, 4, 4))
    frames = np.empty((7, 4, 4))
    pose_frames(q, C, T_base, frame, T_link, T, frames)
    tcp = np.empty((4, 4))
    mul4(frames[6], T_flange_tcp, tcp)
    out = np.zeros(6)
    for i in range(6):
        o = frames[i, :3, 3]
        z0, z1, z2 = frames[i, 0, 2], frames[i, 1, 2], frames[i, 2, 2]
        best = _off_axis(tcp[0, 3] - o[0], tcp[1, 3] - o[1], tcp[2, 3] - o[2], z0, z1, z2)
        best += extra
        for s in range(n):
            if frame[s] < i + 1:
                continue
            for sign in (-1.0, 1.0):
                h = sign * cap_half[s]
                d = _off_axis(
                    T[s, 0, 3] + h * T[s, 0, 2] - o[0],
                    T[s, 1, 3] + h * T[s, 1, 2] - o[1],
                    T[s, 2, 3] + h * T[s, 2, 2] - o[2],
                    z0, z1, z2,
                )  # fmt: skip
                best = max(best, d + cap_r[s])
        out[i] = best
    return out


@njit(cache=True)
def max_displacement(
    qa, qb, extra, shape_r, tcp_r, C, T_base, frame, T_link, cap_half, cap_r, T_flange_tcp
):  # pragma: no cover - compiled
    """Upper bound on the path length of any point of an arm (and of a carried part
    reaching ``extra`` beyond the TCP) along the joint segment qa -> qb: at each
    end, sum_i |dq_i| (r_i + sum_{j>i} |dq_j| Rmax_j), r_i from ``axis_reach`` and
    Rmax_j = max(shape_r_j, tcp_r_j + extra) fixed; the smaller of the two ends."""
    dq = np.abs(qb - qa)
    growth = np.zeros(6)
    acc = 0.0
    for i in range(5, -1, -1):
        growth[i] = acc  # sum over the joints beyond i
        acc += dq[i] * max(shape_r[i], tcp_r[i] + extra)
    best = np.inf
    for q in (qa, qb):
        r = axis_reach(q, C, T_base, frame, T_link, cap_half, cap_r, T_flange_tcp, extra)
        total = 0.0
        for i in range(6):
            total += (r[i] + growth[i]) * dq[i]
        best = min(best, total)
    return best
