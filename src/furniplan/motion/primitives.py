"""Numba tests between posed primitives and convex bounds, each conservative:
it answers True only when the two are certainly more than ``gap`` apart.

A primitive is a pose T (4, 4) (its axis along local z), a kind (CAPSULE,
CYLINDER, BOX), a half length and radius (capsule, cylinder) or half extents
(box), and a bounding capsule (``cap_half``, ``cap_r``: a segment along local
z and a radius that hold it; for a box a sphere). Two convex sets are apart
when their projections on some direction are: the tests try a few directions
with each shape's exact support width along them. Scalars throughout: numba
sends small array products to BLAS, which costs more than the arithmetic.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from furniplan.motion.shape_kinds import BOX, CAPSULE, CYLINDER  # noqa: F401 - kinds and kernels together


@njit(cache=True)
def mul4(A, B, out):  # pragma: no cover - compiled
    """out = A @ B for rigid (4, 4) poses."""
    for i in range(3):
        for j in range(4):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
        out[i, 3] += A[i, 3]
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@njit(cache=True)
def distance(a, b):  # pragma: no cover - compiled
    return np.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2)


@njit(cache=True)
def to_frame(R, t, p, out):  # pragma: no cover - compiled
    """out = R^T (p - t): world point p into the frame whose pose is (R, t)."""
    x, y, z = p[0] - t[0], p[1] - t[1], p[2] - t[2]
    for k in range(3):
        out[k] = R[0, k] * x + R[1, k] * y + R[2, k] * z


@njit(cache=True)
def relative(Ra, ta, Rb, tb, R_out, t_out):  # pragma: no cover - compiled
    """(R_out, t_out) = pose of frame b in frame a: Ra^T Rb, Ra^T (tb - ta)."""
    for i in range(3):
        for j in range(3):
            R_out[i, j] = Ra[0, i] * Rb[0, j] + Ra[1, i] * Rb[1, j] + Ra[2, i] * Rb[2, j]
    to_frame(Ra, ta, tb, t_out)


@njit(cache=True)
def segment_distance(p0, p1, q0, q1):  # pragma: no cover - compiled
    """Distance between segments p0-p1 and q0-q1 (Ericson, Real-Time Collision
    Detection, 5.1.9)."""
    d1x, d1y, d1z = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
    d2x, d2y, d2z = q1[0] - q0[0], q1[1] - q0[1], q1[2] - q0[2]
    rx, ry, rz = p0[0] - q0[0], p0[1] - q0[1], p0[2] - q0[2]
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    eps = 1e-18
    s = 0.0
    t = 0.0
    if a <= eps and e <= eps:
        pass
    elif a <= eps:
        t = min(max(f / e, 0.0), 1.0)
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if e <= eps:
            s = min(max(-c / a, 0.0), 1.0)
        else:
            b = d1x * d2x + d1y * d2y + d1z * d2z
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t = 0.0
                s = min(max(-c / a, 0.0), 1.0)
            elif t > 1.0:
                t = 1.0
                s = min(max((b - c) / a, 0.0), 1.0)
    dx = rx + d1x * s - d2x * t
    dy = ry + d1y * s - d2y * t
    dz = rz + d1z * s - d2z * t
    return np.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True)
def width(R, kind, half, radius, box, u0, u1, u2):  # pragma: no cover - compiled
    """Half width of a primitive with axes R (3x3 columns) along unit (u0, u1, u2)."""
    if kind == BOX:
        w = 0.0
        for k in range(3):
            w += box[k] * abs(u0 * R[0, k] + u1 * R[1, k] + u2 * R[2, k])
        return w
    uz = u0 * R[0, 2] + u1 * R[1, 2] + u2 * R[2, 2]
    if kind == CAPSULE:
        return half * abs(uz) + radius
    return half * abs(uz) + radius * np.sqrt(max(0.0, 1.0 - uz * uz))


@njit(cache=True)
def floor_height(T, kind, half, radius, box):  # pragma: no cover - compiled
    """Height above z = 0 of a posed primitive's lowest point (exact)."""
    return T[2, 3] - width(T, kind, half, radius, box, 0.0, 0.0, 1.0)


@njit(cache=True)
def _apart_along(Ta, ka, ha, ra, ba, Tb, kb, hb, rb, bb, u0, u1, u2, gap):  # pragma: no cover
    norm = np.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    if norm < 1e-9:
        return False
    u0, u1, u2 = u0 / norm, u1 / norm, u2 / norm
    centres = abs(
        u0 * (Ta[0, 3] - Tb[0, 3]) + u1 * (Ta[1, 3] - Tb[1, 3]) + u2 * (Ta[2, 3] - Tb[2, 3])
    )
    wa = width(Ta, ka, ha, ra, ba, u0, u1, u2)
    return centres - wa - width(Tb, kb, hb, rb, bb, u0, u1, u2) > gap


@njit(cache=True)
def shapes_apart(
    Ta, ka, ha, ra, ba, cha, cra, Tb, kb, hb, rb, bb, chb, crb, gap, s0, s1
):  # pragma: no cover - compiled
    """Whether two posed primitives are more than ``gap`` apart: by their bounding
    capsules, else by a separating direction among their axes, the axes' cross
    product and the line between their centres. s0, s1: (2, 3) scratch."""
    for k in range(3):
        s0[0, k] = Ta[k, 3] - cha * Ta[k, 2]
        s0[1, k] = Ta[k, 3] + cha * Ta[k, 2]
        s1[0, k] = Tb[k, 3] - chb * Tb[k, 2]
        s1[1, k] = Tb[k, 3] + chb * Tb[k, 2]
    if segment_distance(s0[0], s0[1], s1[0], s1[1]) - cra - crb > gap:
        return True
    az0, az1, az2 = Ta[0, 2], Ta[1, 2], Ta[2, 2]
    bz0, bz1, bz2 = Tb[0, 2], Tb[1, 2], Tb[2, 2]
    dirs = (
        (az0, az1, az2),
        (bz0, bz1, bz2),
        (az1 * bz2 - az2 * bz1, az2 * bz0 - az0 * bz2, az0 * bz1 - az1 * bz0),
        (Ta[0, 3] - Tb[0, 3], Ta[1, 3] - Tb[1, 3], Ta[2, 3] - Tb[2, 3]),
    )
    for u in dirs:
        if _apart_along(Ta, ka, ha, ra, ba, Tb, kb, hb, rb, bb, u[0], u[1], u[2], gap):
            return True
    for k in range(2):
        if ka == BOX and _apart_along(
            Ta, ka, ha, ra, ba, Tb, kb, hb, rb, bb, Ta[0, k], Ta[1, k], Ta[2, k], gap
        ):
            return True
        if kb == BOX and _apart_along(
            Ta, ka, ha, ra, ba, Tb, kb, hb, rb, bb, Tb[0, k], Tb[1, k], Tb[2, k], gap
        ):
            return True
    return False


@njit(cache=True)
def shape_beyond_planes(
    T, kind, half, radius, box, R_p, t_p, planes, lo, hi, gap, R_l
):  # pragma: no cover - compiled
    """Whether a posed primitive lies more than ``gap`` beyond one of the planes
    lo..hi of a bound posed at (R_p, t_p): then it is that far from the part.
    R_l: (3, 3) scratch."""
    for i in range(3):
        for j in range(3):
            R_l[i, j] = R_p[0, i] * T[0, j] + R_p[1, i] * T[1, j] + R_p[2, i] * T[2, j]
    x, y, z = T[0, 3] - t_p[0], T[1, 3] - t_p[1], T[2, 3] - t_p[2]
    c0 = R_p[0, 0] * x + R_p[1, 0] * y + R_p[2, 0] * z
    c1 = R_p[0, 1] * x + R_p[1, 1] * y + R_p[2, 1] * z
    c2 = R_p[0, 2] * x + R_p[1, 2] * y + R_p[2, 2] * z
    for k in range(lo, hi):
        n0, n1, n2 = planes[k, 0], planes[k, 1], planes[k, 2]
        lowest = n0 * c0 + n1 * c1 + n2 * c2 - planes[k, 3]
        if lowest - width(R_l, kind, half, radius, box, n0, n1, n2) > gap:
            return True
    return False


@njit(cache=True)
def points_beyond_planes(R, t, points, plo, phi, planes, lo, hi, gap):  # pragma: no cover
    """Whether the points plo..phi, mapped by (R, t) into a bound's frame, all lie
    more than ``gap`` beyond one of its planes lo..hi."""
    for k in range(lo, hi):
        n0, n1, n2 = planes[k, 0], planes[k, 1], planes[k, 2]
        # The plane's normal in the points' frame, and its offset there.
        m0 = R[0, 0] * n0 + R[1, 0] * n1 + R[2, 0] * n2
        m1 = R[0, 1] * n0 + R[1, 1] * n1 + R[2, 1] * n2
        m2 = R[0, 2] * n0 + R[1, 2] * n1 + R[2, 2] * n2
        off = n0 * t[0] + n1 * t[1] + n2 * t[2] - planes[k, 3]
        clear = True
        for v in range(plo, phi):
            if m0 * points[v, 0] + m1 * points[v, 1] + m2 * points[v, 2] + off <= gap:
                clear = False
                break
        if clear:
            return True
    return False
