"""The UR arm's closed-form IK, compiled: every solution (``ur_ik``), each
checked by forward kinematics, and the one on a branch nearest a reference
configuration (``on_branch``, ``ik_on_branch``)."""

from __future__ import annotations

import numpy as np
from numba import njit

from furniplan.motion.primitives import (
    mul4,
)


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
    0, pi/2, -pi/2, 0), as ``dh_link_constants`` has them): the configurations placing the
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
