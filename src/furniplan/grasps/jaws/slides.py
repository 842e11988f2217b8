"""Grasp frames slid along their approach: towards the edge behind the pads, so
the palm stands off a panel gripped far from its edge (``edge_shift``); drawn
back so the fingertips stop short of the part's far side, so the part can be
picked lying on it (``tip_shift``), the part then held by the pads' tips when it
is lower than half the pads.
"""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.grasps.jaws.contact import MIN_OVERLAP_M
from furniplan.grasps.jaws.rays import first_hits
from furniplan.robot.tool import ParallelJawTool

TIP_ROOM_M = 0.006  # fingertips stop this short of a part's far side (to lie on it)
TIP_LOW_M = 0.0035  # or, for a part too thin for that, this short (the staging clearance 3 mm)


def edge_shift(
    mesh: trimesh.Trimesh, tool: ParallelJawTool, T: NDArray[np.float64], w: NDArray[np.float64]
) -> list[NDArray[np.float64] | None]:
    """Each ``T`` slid along its approach so the part's edge behind the pads lies midway
    between the pads' top and the palm's face: the pads stay whole on the faces,
    the palm stands off the edge. None where there is no such edge (the ray back
    towards the flange does not leave the part, or leaves it near enough already)
    or the faces do not go on parallel, ``w`` apart, at the slid centre.

    T: (n, 4, 4) T_part_tcp with x the grasp axis, z the approach; w: (n,) widths, metres.
    """
    want = 0.5 * (0.5 * tool.pad_length_m + tool.length_m - tool.palm_depth_m)
    return _slide(mesh, T, w, -1.0, want)


def tip_shift(
    mesh: trimesh.Trimesh, tool: ParallelJawTool, T: NDArray[np.float64], w: NDArray[np.float64]
) -> list[NDArray[np.float64] | None]:
    """Each ``T`` drawn back along its approach so the fingertips stop ``TIP_ROOM_M``
    short of the part's far side: a grasp the part can be picked with lying on
    that side, the fingers clear of the floor (the pads then cover less of the
    faces). Where the faces do not go on at the drawn-back centre (a part thinner
    than the pads), the tips stop ``TIP_LOW_M`` short instead, the TCP beyond the
    part: a fingertip grasp, kept when the part's faces span ``MIN_OVERLAP_M`` of
    the pads at least (``pad_patches`` checks the contact). None where the tips
    stop short of the far side already, or the part is too thin for either."""
    half = 0.5 * tool.pad_length_m
    out = _slide(mesh, T, w, 1.0, half + TIP_ROOM_M)
    n = len(T)
    if not n:
        return out
    c, z = T[:, :3, 3], T[:, :3, 2]
    far = np.full(n, np.nan)
    near = np.full(n, np.nan)
    for look, into in ((1.0, far), (-1.0, near)):
        hit, ray, _ = first_hits(mesh, c, look * z)
        into[ray] = np.linalg.norm(hit - c[ray], axis=1)
    for i in range(n):
        if out[i] is not None or not (np.isfinite(far[i]) and np.isfinite(near[i])):
            continue
        move = half + TIP_LOW_M - far[i]
        if move <= 1e-4 or far[i] + near[i] - TIP_LOW_M < MIN_OVERLAP_M:
            continue
        Ti = T[i].copy()
        Ti[:3, 3] = c[i] - move * z[i]
        out[i] = Ti
    return out


def _slide(
    mesh: trimesh.Trimesh,
    T: NDArray[np.float64],
    w: NDArray[np.float64],
    look: float,
    want: float,
) -> list[NDArray[np.float64] | None]:
    """Each ``T`` moved back along its approach (towards the flange) so that the part's
    boundary, seen from the TCP along ``look`` × the approach, lies ``want`` away:
    behind (look −1) when it lies farther, ahead (look +1) when nearer."""
    n = len(T)
    out: list[NDArray[np.float64] | None] = [None] * n
    if not n:
        return out
    x, z, c = T[:, :3, 0], T[:, :3, 2], T[:, :3, 3]
    hit, ray, _ = first_hits(mesh, c, look * z)
    dist = np.full(n, np.nan)
    dist[ray] = np.linalg.norm(hit - c[ray], axis=1)  # the TCP to the boundary
    move = dist - want if look < 0 else want - dist
    go = np.flatnonzero(move > 1e-4)
    if not len(go):
        return out
    c2 = c[go] - move[go][:, None] * z[go]
    # The faces go on under the slid pads: each side's surface at w/2 from the centre.
    hit, ray, tri = first_hits(mesh, np.vstack([c2, c2]), np.vstack([x[go], -x[go]]))
    m = len(go)
    d = np.full(2 * m, np.inf)
    d[ray] = np.linalg.norm(hit - np.vstack([c2, c2])[ray], axis=1)
    level = np.zeros(2 * m)
    level[ray] = np.abs(
        np.einsum("ij,ij->i", mesh.face_normals[tri], np.vstack([x[go], x[go]])[ray])
    )
    ok = (np.abs(d - 0.5 * np.r_[w[go], w[go]]) <= 5e-4) & (level >= 0.95)
    for i in np.flatnonzero(ok[:m] & ok[m:]).tolist():
        Ti = T[go[i]].copy()
        Ti[:3, 3] = c2[i]
        out[int(go[i])] = Ti
    return out
