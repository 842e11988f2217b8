"""A tool path walked by IK on one branch, compiled: ``walk`` is the loop of
``two_arm.cartesian.follow`` (interpolation, IK, the displacement bound, the
step's adaptation), run until it ends, fails, fills its buffers or needs an IK
the closed form does not give (``follow`` then asks the slower solver and
resumes it).

Its poses are numpy's to the bit: numpy's small matrix products (OpenBLAS's
kernels) round as one chain of fused multiply-adds per entry, so ``_mm`` does the
same, and numpy's dot of two 3-vectors as plain products summed in order.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from furniplan.motion.fused import fma
from furniplan.motion.ik_kernels import ik_on_branch
from furniplan.motion.reach_kernels import max_displacement

DONE, NEEDS_IK, JUMPS, FULL = 0, 1, 2, 3
"""What ``walk`` returns: the path is followed; the closed form found no IK at the
pose it left in ``T_out``; a joint jumps by too much there (``q_out``); the
buffers are full."""


@njit(cache=True)
def _mm(A, B, n, out):  # pragma: no cover - compiled
    """out[:n, :n] = A[:n, :n] @ B[:n, :n], rounded as numpy's product is."""
    for i in range(n):
        for j in range(n):
            acc = A[i, 0] * B[0, j]
            for k in range(1, n):
                acc = fma(A[i, k], B[k, j], acc)  # type: ignore[call-arg]
            out[i, j] = acc


@njit(cache=True)
def _exp(w0, w1, w2, out):  # pragma: no cover - compiled
    """out (3, 3): the rotation of rotation vector w (Rodrigues), as numpy computes it."""
    angle = np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    out[:, :] = 0.0
    for i in range(3):
        out[i, i] = 1.0
    if angle < 1e-12:
        return
    K = np.zeros((3, 3))
    k0, k1, k2 = w0 / angle, w1 / angle, w2 / angle
    K[0, 1], K[0, 2], K[1, 0], K[1, 2], K[2, 0], K[2, 1] = -k2, k1, k2, -k0, -k1, k0
    KK = np.empty((3, 3))
    _mm(K, K, 3, KK)
    s, c = np.sin(angle), 1.0 - np.cos(angle)
    for i in range(3):
        for j in range(3):
            out[i, j] = out[i, j] + s * K[i, j] + c * KK[i, j]


@njit(cache=True)
def _on_line(T_a, T_b, w, angle, u, out):  # pragma: no cover - compiled
    """out (4, 4): the pose a fraction u of the way from T_a to T_b, w (3,) the
    rotation vector between their orientations and angle its norm."""
    out[:, :] = T_a
    if angle > 0.0:
        E = np.empty((3, 3))
        _exp(u * w[0], u * w[1], u * w[2], E)
        _mm(T_a, E, 3, out)
    for i in range(3):
        out[i, 3] = (1.0 - u) * T_a[i, 3] + u * T_b[i, 3]


@njit(cache=True)
def _ik(T, ik, q_ref, out):  # pragma: no cover - compiled
    """``ArmKinematics.ik_on_branch``'s closed form at the TCP pose T into out (6,);
    whether it found one. ik: (T_base_world, T_tcp_flange, DH constants, branch
    signs, lower, upper)."""
    T_base_world, T_tcp_flange, C, signs, lower, upper = ik
    M = np.empty((4, 4))
    F = np.empty((4, 4))
    _mm(T_base_world, T, 4, M)
    _mm(M, T_tcp_flange, 4, F)
    q, found = ik_on_branch(F, C, signs, q_ref, lower, upper)
    out[:] = q
    return found


@njit(cache=True)
def walk(path, ik, reach, state, q_out, T_out):  # pragma: no cover - compiled
    """Walk the tool path from ``state`` on; one of DONE, NEEDS_IK, JUMPS, FULL.

    path: (poses (k, 4, 4), w (k-1, 3) and angle (k-1,) the rotation vectors between
        consecutive poses and their norms, length (k-1,) each segment's length,
        limits: (step_m, h_min, extra radius, largest joint step)).
    ik: ``_ik``'s arrays. reach: ``max_displacement``'s arrays after ``extra``.
    state: (segment, configurations kept, a solved IK waiting (0 or 1)) int (3,),
        (u, h) float (2,), qs (cap, 6), reached (cap, 4, 4): what it has kept,
        updated as it walks; q_out (6,): the waiting IK solution, in and out.
    """
    poses, w, angle, length, limits = path
    step_m, h_min, extra, max_jump = limits[0], limits[1], limits[2], limits[3]
    at, uh, qs, reached = state
    T = np.empty((4, 4))
    q = np.empty(6)
    while at[0] < len(length):
        i = at[0]
        L = length[i]
        while uh[0] < 1.0:
            n = at[1]
            if n == len(qs):
                return FULL
            u, h = uh[0], uh[1]
            if L <= 0.0 or u + h / L >= 1.0 - 1e-9:
                u_next = 1.0
                T[:, :] = poses[i + 1]
            else:
                u_next = u + h / L
                _on_line(poses[i], poses[i + 1], w[i], angle[i], u_next, T)
            if at[2] == 1:
                q[:] = q_out
                at[2] = 0
            elif not _ik(T, ik, qs[n - 1], q):
                T_out[:, :] = T
                return NEEDS_IK
            jump = np.max(np.abs(q - qs[n - 1]))
            moved = max_displacement(qs[n - 1], q, extra, *reach)
            taken = (u_next - u) * L
            # The step that would move 0.8 of the limits, at the rate of this one.
            fit = taken * min(0.8 * step_m / max(moved, 1e-12), 0.8 * max_jump / max(jump, 1e-12))
            if moved <= step_m and jump <= max_jump:
                qs[n] = q
                reached[n] = T
                at[1] = n + 1
                uh[0] = u_next
                # At most twice the step meant (a step cut short at a pose of the path
                # says how fast the arm moves, not how far the next step may go).
                if taken > 0.0:
                    uh[1] = max(h_min, min(2.0 * h, fit))
                continue
            if taken <= h_min:
                q_out[:] = q
                T_out[:, :] = T
                return JUMPS
            uh[1] = max(0.5 * h_min, min(0.5 * taken, fit))
        at[0] = i + 1
        uh[0] = 0.0
    return DONE
