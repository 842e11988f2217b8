"""The batched validity kernel: forward kinematics of many configurations and
the conservative tests of ``motion/primitives.py`` over every pair of a scene.

Each pair is either cleared (certainly apart by more than the margin) or left
to the caller, which decides it with the exact check on the real geometry
(``two_arm/batched_scene.py``); only the floor tests, exact here, decide a
collision. So a state called free is free, and a state called in collision is
in collision on the real shapes.

An arm is its primitives (``primitives.py``), posed from DH frames; a part is
its ``ConvexBound`` (planes and corners in its own frame) at a pose.

The arm is posed by ``pose_kernels.py``; the arm's displacement bound is
``reach_kernels.py``'s and its closed-form IK ``ik_kernels.py``'s.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from furniplan.motion.pose_kernels import shape_poses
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
def _note(unsure, i, count, kind, a, b):  # pragma: no cover - compiled
    """Record one pair left to the exact check; returns the new count."""
    if count < MAX_UNSURE:
        unsure[i, count, 0] = kind
        unsure[i, count, 1] = a
        unsure[i, count, 2] = b
    return count + 1


# One function on purpose, over the 80-line rule: cut into @njit helpers the same
# checks ran slower per configuration, at best of 400 runs: 1.17x inlined into it
# (``inline="always"``) taking the scene's tuples, 1.88x taking the arrays unpacked
# once, 1.31x called (``cache=True``).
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
