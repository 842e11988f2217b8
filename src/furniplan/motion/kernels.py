"""The batched validity kernel: forward kinematics of many configurations and
the conservative tests of ``motion/primitives.py`` over every pair of a scene.

Each pair is either cleared (certainly apart by more than the margin) or left
to the caller, which decides it with the exact check on the real geometry
(``assembly/batched_scene.py``); only the floor tests, exact here, decide a
collision. So a state called free is free, and a state called in collision is
in collision on the real shapes.

An arm is its primitives (``primitives.py``), posed from DH frames; a part is
its ``ConvexBound`` (planes and corners in its own frame) at a pose.

Beside the validity kernel: the arm's displacement bound along a joint segment
(``max_displacement``), and the UR arm's closed-form IK on one branch
(``ur_ik``, ``ik_on_branch``), each solution checked by forward kinematics.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from furniplan.motion.primitives import (
    distance,
    floor_height,
    mul4,
    points_beyond_planes,
    relative,
    shape_beyond_planes,
    shapes_apart,
)

FREE, HIT, UNSURE = 0, 1, 2
"""Status of one configuration: decided free, decided in collision, some pairs left
to the exact check."""

SELF, OTHER, PART, TOUCH, CARRIED_ARM, CARRIED_OTHER, CARRIED_FIXED, CARRIED_PART = range(8)
"""Kinds of pair left to the exact check: (kind, a, b), a an arm shape index (or -1)
and b the index of the other shape, other-arm shape, or part."""

MAX_UNSURE = 48
"""Pairs one configuration may leave to the exact check; beyond, every pair is checked."""


@njit(cache=True)
def shape_poses(q, C, T_base, frame, T_link, out, flange):  # pragma: no cover - compiled
    """Write the world poses of an arm's shapes at q (6,) into out (s, 4, 4), and
    the flange's into flange (4, 4).

    C: (6, 4, 4) constant DH parts; T_base: (4, 4); frame: (s,) DH frame each
    shape moves with (-1: fixed in the world, T_link is then its world pose);
    T_link: (s, 4, 4)."""
    frames = np.empty((7, 4, 4))
    _pose_frames(q, C, T_base, frame, T_link, out, frames)
    flange[:, :] = frames[6]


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
    _pose_frames(q, C, T_base, frame, T_link, T, frames)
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


@njit(cache=True)
def on_branch(raw, wx, wy, signs, q_ref, lower, upper):  # pragma: no cover - compiled
    """The IK solution of ``raw`` (k, 6) on the branch ``signs`` (shoulder, elbow,
    wrist: +1 or -1) nearest ``q_ref``, each joint wrapped by whole turns to the
    equivalent within [lower, upper] nearest ``q_ref``; (q, found). (wx, wy): the
    wrist centre in the base frame, shared by every branch."""
    best = np.inf
    out = np.empty(6)
    found = False
    q = np.empty(6)
    two_pi = 2.0 * np.pi
    for k in range(len(raw)):
        inside = True
        for j in range(6):
            v = raw[k, j] + two_pi * np.round((q_ref[j] - raw[k, j]) / two_pi)
            if v > upper[j] + 1e-12:
                v -= two_pi
            if v < lower[j] - 1e-12:
                v += two_pi
            if v < lower[j] - 1e-12 or v > upper[j] + 1e-12:
                inside = False
            q[j] = min(max(v, lower[j]), upper[j])
        if not inside:
            continue
        shoulder = 1 if np.cos(q[0]) * wx + np.sin(q[0]) * wy >= 0.0 else -1
        elbow = 1 if q[2] >= 0.0 else -1
        wrist = 1 if np.sin(q[4]) >= 0.0 else -1
        if shoulder != signs[0] or elbow != signs[1] or wrist != signs[2]:
            continue
        d = 0.0
        for j in range(6):
            d += (q[j] - q_ref[j]) ** 2
        if d < best:
            best = d
            out[:] = q
            found = True
    return out, found


@njit(cache=True)
def _off_axis(x, y, z, a0, a1, a2):  # pragma: no cover - compiled
    """Distance of the point (x, y, z) from the line through 0 along unit (a0, a1, a2)."""
    along = x * a0 + y * a1 + z * a2
    return np.sqrt(max(x * x + y * y + z * z - along * along, 0.0))


@njit(cache=True)
def _pose_frames(q, C, T_base, frame, T_link, out, frames):  # pragma: no cover - compiled
    """DH frames 0..6 at q into frames (7, 4, 4), the shapes' world poses into out."""
    frames[0] = T_base
    link = np.zeros((4, 4))
    for k in range(6):
        c, s = np.cos(q[k]), np.sin(q[k])
        for j in range(4):
            link[0, j] = c * C[k, 0, j] - s * C[k, 1, j]
            link[1, j] = s * C[k, 0, j] + c * C[k, 1, j]
            link[2, j] = C[k, 2, j]
            link[3, j] = C[k, 3, j]
        mul4(frames[k], link, frames[k + 1])
    for i in range(len(frame)):
        if frame[i] < 0:
            out[i] = T_link[i]
        else:
            mul4(frames[frame[i]], T_link[i], out[i])


@njit(cache=True)
def _note(unsure, i, count, kind, a, b):  # pragma: no cover - compiled
    """Record one pair left to the exact check; returns the new count."""
    if count < MAX_UNSURE:
        unsure[i, count, 0] = kind
        unsure[i, count, 1] = a
        unsure[i, count, 2] = b
    return count + 1


@njit(cache=True)
def check_configs(  # noqa: PLR0913 - the scene's frozen arrays
    qs,
    order,
    arm,
    other,
    parts,
    carried,
    limits,
    status,
    unsure,
    n_unsure,
):  # pragma: no cover - compiled
    """Check configurations qs[order[0]], qs[order[1]], ... until one is decided in
    collision. Writes ``status`` (FREE, HIT, UNSURE), and for UNSURE the pairs left to
    the exact check in ``unsure[i, :n_unsure[i]]`` (n_unsure[i] = -1: too many, check
    the whole configuration). Returns how many entries of ``order`` were examined.

    arm: (C, T_base, frame, T_link, kind, half, radius, box, cap_half, cap_r, moving,
    contact, self_pairs); other: (T, kind, half, radius, box, cap_half, cap_r) of
    the other arm posed; parts: (R, t, centre, radius, touch, plane_lo, planes,
    corner_lo, corners); carried: (present, T_flange_part, planes, corners, hull,
    centre, radius); limits: (carried_free, margin, floor_arm, floor_carried)."""
    C, T_base, frame, T_link, kind, half, radius, box, cap_h, cap_r, moving, contact, pairs = arm
    oT, okind, ohalf, oradius, obox, ocap_h, ocap_r = other
    pR, pt, pcentre, pradius, ptouch, plane_lo, planes, corner_lo, corners = parts
    has_carried, T_flange_part, c_planes, c_corners, c_hull, c_centre, c_radius = carried
    carried_free, margin, floor_arm, floor_carried = limits
    n_shapes = len(frame)
    T = np.empty((n_shapes, 4, 4))
    T_flange = np.empty((4, 4))
    T_part = np.empty((4, 4))
    s0 = np.empty((2, 3))
    s1 = np.empty((2, 3))
    R_l = np.empty((3, 3))
    R_rel = np.empty((3, 3))
    t_rel = np.empty(3)
    bound = cap_h + cap_r
    obound = ocap_h + ocap_r
    for step in range(len(order)):
        i = order[step]
        shape_poses(qs[i], C, T_base, frame, T_link, T, T_flange)
        hit = False
        # Floor: exact for the arm's moving primitives and the carried part's hull.
        for s in range(n_shapes):
            if moving[s] and floor_height(T[s], kind[s], half[s], radius[s], box[s]) < (
                floor_arm + margin
            ):
                hit = True
                break
        if not hit and has_carried:
            mul4(T_flange, T_flange_part, T_part)
            if carried_free:
                lowest = np.inf
                for v in range(len(c_hull)):
                    z = T_part[2, 3]
                    for k in range(3):
                        z += T_part[2, k] * c_hull[v, k]
                    lowest = min(lowest, z)
                hit = lowest < floor_carried + margin
        if hit:
            status[i] = HIT
            return step + 1
        count = 0
        # Self: shapes two or more links apart, and against the own pedestal.
        for k in range(len(pairs)):
            a, b = pairs[k, 0], pairs[k, 1]
            if distance(T[a, :3, 3], T[b, :3, 3]) - bound[a] - bound[b] > 0.0:
                continue
            if not shapes_apart(
                T[a], kind[a], half[a], radius[a], box[a], cap_h[a], cap_r[a],
                T[b], kind[b], half[b], radius[b], box[b], cap_h[b], cap_r[b], 0.0, s0, s1,
            ):  # fmt: skip
                count = _note(unsure, i, count, SELF, a, b)
        for a in range(n_shapes):
            if not moving[a]:
                continue
            # The other arm, still.
            for b in range(len(okind)):
                if distance(T[a, :3, 3], oT[b, :3, 3]) - bound[a] - obound[b] > margin:
                    continue
                if not shapes_apart(
                    T[a], kind[a], half[a], radius[a], box[a], cap_h[a], cap_r[a],
                    oT[b], okind[b], ohalf[b], oradius[b], obox[b], ocap_h[b], ocap_r[b],
                    margin, s0, s1,
                ):  # fmt: skip
                    count = _note(unsure, i, count, OTHER, a, b)
            # Parts: the ones the tool touches are left out for its contact shapes.
            for p in range(len(pt)):
                if ptouch[p] and contact[a]:
                    continue
                if distance(T[a, :3, 3], pcentre[p]) - bound[a] - pradius[p] > margin:
                    continue
                if not shape_beyond_planes(
                    T[a], kind[a], half[a], radius[a], box[a], pR[p], pt[p], planes,
                    plane_lo[p], plane_lo[p + 1], margin, R_l,
                ):  # fmt: skip
                    count = _note(unsure, i, count, TOUCH if ptouch[p] else PART, a, p)
        if has_carried:
            Rc = T_part[:3, :3]
            tc = T_part[:3, 3]
            centre = np.empty(3)
            for k in range(3):
                centre[k] = tc[k] + Rc[k, 0] * c_centre[0] + Rc[k, 1] * c_centre[1]
                centre[k] += Rc[k, 2] * c_centre[2]
            n_cp = len(c_planes)
            # The arm's own primitives but the tool's contact shapes, then the other arm.
            for a in range(n_shapes):
                if contact[a] or distance(T[a, :3, 3], centre) - bound[a] - c_radius > margin:
                    continue
                if not shape_beyond_planes(
                    T[a], kind[a], half[a], radius[a], box[a], Rc, tc, c_planes, 0, n_cp,
                    margin, R_l,
                ):  # fmt: skip
                    count = _note(
                        unsure, i, count, CARRIED_ARM if moving[a] else CARRIED_FIXED, a, a
                    )
            for b in range(len(okind)):
                if distance(oT[b, :3, 3], centre) - obound[b] - c_radius > margin:
                    continue
                if not shape_beyond_planes(
                    oT[b], okind[b], ohalf[b], oradius[b], obox[b], Rc, tc, c_planes, 0,
                    n_cp, margin, R_l,
                ):  # fmt: skip
                    count = _note(unsure, i, count, CARRIED_OTHER, -1, b)
            if carried_free:
                for p in range(len(pt)):
                    if distance(pcentre[p], centre) - pradius[p] - c_radius > margin:
                        continue
                    # Part p's corners against the carried planes, then the carried
                    # corners against p's planes.
                    relative(Rc, tc, pR[p], pt[p], R_rel, t_rel)
                    if points_beyond_planes(
                        R_rel, t_rel, corners, corner_lo[p], corner_lo[p + 1], c_planes, 0,
                        n_cp, margin,
                    ):  # fmt: skip
                        continue
                    relative(pR[p], pt[p], Rc, tc, R_rel, t_rel)
                    if points_beyond_planes(
                        R_rel, t_rel, c_corners, 0, len(c_corners), planes, plane_lo[p],
                        plane_lo[p + 1], margin,
                    ):  # fmt: skip
                        continue
                    count = _note(unsure, i, count, CARRIED_PART, -1, p)
        if count == 0:
            status[i] = FREE
        else:
            status[i] = UNSURE
            n_unsure[i] = count if count <= MAX_UNSURE else -1
    return len(order)


@njit(cache=True)
def _dh_link(C, k, q, out):  # pragma: no cover - compiled
    """out (4, 4) = Rz(q) C[k], the DH transform of link k + 1 at joint angle q."""
    c, s = np.cos(q), np.sin(q)
    for j in range(4):
        out[0, j] = c * C[k, 0, j] - s * C[k, 1, j]
        out[1, j] = s * C[k, 0, j] + c * C[k, 1, j]
        out[2, j] = C[k, 2, j]
        out[3, j] = C[k, 3, j]


@njit(cache=True)
def _rigid_inverse(T, out):  # pragma: no cover - compiled
    """out (4, 4) = T^-1 for a rigid transform T."""
    for i in range(3):
        for j in range(3):
            out[i, j] = T[j, i]
        out[i, 3] = -(T[0, i] * T[0, 3] + T[1, i] * T[1, 3] + T[2, i] * T[2, 3])
        out[3, i] = 0.0
    out[3, 3] = 1.0


IK_TOL = 1e-9
"""How closely (rotation entries, metres) a solution of ``ur_ik`` must reach the pose."""


@njit(cache=True)
def ur_ik(T, C, out):  # pragma: no cover - compiled
    """Closed-form IK of a UR arm (DH parameters: d2 = d3 = a4 = 0, alpha = (pi/2, 0,
    0, pi/2, -pi/2, 0), as ``_dh_constant`` has them): the configurations placing the
    flange (DH frame 6) at T (4, 4, in the DH base frame) into out (8, 6); returns how
    many. Each is kept only if forward kinematics reaches T within ``IK_TOL``; wrist-
    singular poses (sin q5 = 0), where the joints 4 and 6 are not apart, give none."""
    a2, a3, d4, d6 = C[1, 0, 3], C[2, 0, 3], C[3, 2, 3], C[5, 2, 3]
    # The wrist centre (DH frame 5's origin) lies d4 off the arm's plane along z1.
    px = T[0, 3] - d6 * T[0, 2]
    py = T[1, 3] - d6 * T[1, 2]
    r = np.sqrt(px * px + py * py)
    n = 0
    if r <= abs(d4) or r < 1e-12:
        return n
    psi = np.arctan2(py, px)
    phi = np.arcsin(d4 / r)
    L1 = np.empty((4, 4))
    L5 = np.empty((4, 4))
    L6 = np.empty((4, 4))
    inv1 = np.empty((4, 4))
    inv5 = np.empty((4, 4))
    inv6 = np.empty((4, 4))
    inv4c = np.empty((4, 4))
    M = np.empty((4, 4))
    M2 = np.empty((4, 4))
    A = np.empty((4, 4))
    F = np.empty((4, 4))
    F2 = np.empty((4, 4))
    L = np.empty((4, 4))
    _rigid_inverse(C[3], inv4c)
    q = np.empty(6)
    for q1 in (psi + phi, psi + np.pi - phi):
        s1, c1 = np.sin(q1), np.cos(q1)
        # z1 = (sin q1, -cos q1, 0): z1 . z6 = cos q5; z1 . x6 = sin q5 cos q6,
        # z1 . y6 = -sin q5 sin q6.
        c5 = T[0, 2] * s1 - T[1, 2] * c1
        if abs(c5) > 1.0:
            continue
        for sign5 in (1.0, -1.0):
            q5 = sign5 * np.arccos(c5)
            s5 = np.sin(q5)
            if abs(s5) < 1e-9:
                continue
            q6 = np.arctan2(-(T[0, 1] * s1 - T[1, 1] * c1) / s5, (T[0, 0] * s1 - T[1, 0] * c1) / s5)
            # Frames 1..4 in between: A = T12 T23 Rz(q4) = Rz(q2) Tx(a2) Rz(q3) Tx(a3) Rz(q4).
            _dh_link(C, 0, q1, L1)
            _dh_link(C, 4, q5, L5)
            _dh_link(C, 5, q6, L6)
            _rigid_inverse(L1, inv1)
            _rigid_inverse(L5, inv5)
            _rigid_inverse(L6, inv6)
            mul4(inv1, T, M)
            mul4(M, inv6, M2)
            mul4(M2, inv5, M)
            mul4(M, inv4c, A)
            x, y = A[0, 3], A[1, 3]
            c3 = (x * x + y * y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
            if abs(c3) > 1.0:
                continue
            for sign3 in (1.0, -1.0):
                q3 = sign3 * np.arccos(c3)
                q2 = np.arctan2(y, x) - np.arctan2(a3 * np.sin(q3), a2 + a3 * np.cos(q3))
                q4 = np.arctan2(A[1, 0], A[0, 0]) - q2 - q3
                q[0], q[1], q[2], q[3], q[4], q[5] = q1, q2, q3, q4, q5, q6
                # Forward kinematics must give T back.
                F[:, :] = 0.0
                for i in range(4):
                    F[i, i] = 1.0
                for k in range(6):
                    _dh_link(C, k, q[k], L)
                    mul4(F, L, F2)
                    F[:, :] = F2
                err = 0.0
                for i in range(3):
                    for j in range(4):
                        err = max(err, abs(F[i, j] - T[i, j]))
                if err <= IK_TOL:
                    out[n, :] = q
                    n += 1
    return n


@njit(cache=True)
def ik_on_branch(T, C, signs, q_ref, lower, upper):  # pragma: no cover - compiled
    """``on_branch`` over the solutions of ``ur_ik`` of the flange pose T (4, 4, DH base
    frame): (q, found)."""
    raw = np.empty((8, 6))
    n = ur_ik(T, C, raw)
    d6 = C[5, 2, 3]
    wx = T[0, 3] - d6 * T[0, 2]
    wy = T[1, 3] - d6 * T[1, 2]
    return on_branch(raw[:n], wx, wy, signs, q_ref, lower, upper)
