"""Where the jaws' pads meet a part: how much of the pads lies on its faces
(``pad_cover``, for ranking), whether the pads closing through the TCP meet
faces they bear on (``square_at_tcp``), and each pad's contact patch over a grid
of points on its face (``pad_patches``): what the simulator's pick check closes
the pads on, and what the torsion is checked on. The pads' compliance and the
slant they conform to are ``pads.py``'s, shared with the simulator.
"""

from __future__ import annotations

from typing import NamedTuple

import coal
import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.geometry.coal_mesh import bvh, transform3s
from furniplan.grasps.jaws.friction import pad_r_eff
from furniplan.grasps.jaws.pads import (
    MIN_OVERLAP_M,
    PAD_COMPLIANCE_M,
    PAD_POINTS,
    max_slant_deg,
    pad_offsets,
    ridge_points,
)
from furniplan.grasps.jaws.rays import first_hits
from furniplan.grasps.jaws.segment_kernel import segment_first_hits
from furniplan.grasps.jaws.vec3 import cross3
from furniplan.robot.tool import ParallelJawTool

PAD_GRID = 3  # pad points per side checked on the part, per direction
OFF_M = 5e-4  # a pad's first contact this far inside the width gripped meets another face

__all__ = ["MIN_OVERLAP_M", "PadPatches", "pad_cover", "pad_patches",
           "square_at_tcp", "torsion_lever"]  # fmt: skip


def pad_cover(
    mesh: trimesh.Trimesh,
    tool: ParallelJawTool,
    T: NDArray[np.float64],
    w: NDArray[np.float64],
    each: bool = False,
) -> NDArray[np.float64]:
    """(n,) fraction of points over both pads under which the part's surface lies in
    the pad's plane (within 1 mm): 1 when the pads sit fully on the part; with
    ``each``, the smaller of the two pads' fractions.

    T: (n, 4, 4) T_part_tcp; w: (n,) the widths gripped, metres."""
    if not len(T):
        return np.zeros(0)
    u = np.linspace(-0.4, 0.4, PAD_GRID)
    gy, gz = np.meshgrid(u * tool.pad_width_m, u * tool.pad_length_m)
    off = np.stack([gy.ravel(), gz.ravel()], axis=1)  # (k, 2)
    x, y, z, c = T[:, None, :3, 0], T[:, None, :3, 1], T[:, None, :3, 2], T[:, None, :3, 3]
    standoff = 0.01
    origins, dirs = [], []
    for s in (-1.0, 1.0):
        base = c + s * (0.5 * w[:, None, None] + standoff) * x
        origins.append(base + off[None, :, :1] * y + off[None, :, 1:] * z)
        dirs.append(np.broadcast_to(-s * x, origins[-1].shape))
    o = np.concatenate(origins, axis=1).reshape(-1, 3)
    d = np.concatenate(dirs, axis=1).reshape(-1, 3)
    # Only a face within 1 mm of the pad's plane counts: the rays need go no farther.
    hit, ray, _ = first_hits(mesh, o, d, max_ahead=standoff + 2e-3)
    dist = np.full(len(o), np.inf)
    dist[ray] = np.linalg.norm(hit - o[ray], axis=1)
    on = (np.abs(dist - standoff) <= 1e-3).reshape(len(T), 2, -1)
    per_pad = on.mean(axis=2)
    return np.asarray(per_pad.mean(axis=1) if not each else per_pad.min(axis=1), dtype=float)


def square_at_tcp(
    mesh: trimesh.Trimesh, tool: ParallelJawTool, T: NDArray[np.float64], w: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """(n,) whether each pad, closing along the grasp axis through the TCP from the
    jaws' opening round the part (``w`` (n,) wide) towards the TCP, first meets a
    face of the part that faces it, off square to the axis by no more than the
    pads conform to (``max_slant_deg``). A bore or pocket between the pads is
    never touched, so it does not count."""
    n = len(T)
    x, c = T[:, :3, 0], T[:, :3, 3]
    half = 0.5 * np.array([tool.approach_width_m(float(v)) for v in w])
    out = np.vstack([x, -x])  # each pad's side, from the TCP
    start = np.vstack([c, c]) + np.r_[half, half][:, None] * out
    hit, ray, tri = first_hits(mesh, start, -out, max_ahead=float(half.max()) + 1e-3)
    ok = np.zeros(2 * n, dtype=bool)
    dist = np.linalg.norm(hit - start[ray], axis=1)
    facing = np.einsum("ij,ij->i", mesh.face_normals[tri], out[ray])
    ok[ray] = (dist <= np.r_[half, half][ray]) & (facing >= np.cos(np.radians(max_slant_deg())))
    return np.asarray(ok[:n] & ok[n:])


class PadPatches(NamedTuple):
    """Where the pads of n grasps hold the part (``pad_patches``).

    ok: (n,) bool, the pads hold it there; centre: (n, 3) the middle of the points
    both pads touch, part frame, on the grasp axis's line; r_eff: (n,) the radius
    (m) the pads' torsional friction acts at (μ F r_eff each); overlap: (n,) the
    contact's span along the fingers, a cell's length per row, metres; line: (n,)
    bool, a line contact across the pads on a surface curving away from it;
    curved: (n,) bool, both pads' patches lie across the pads with the surface
    curving away from them along the fingers (``_curves_away``), held or not;
    slant_deg: (n,) the largest angle (degrees) between the grasp axis and the
    faces the pads bear on, or where a pad bears on none, the least it touches
    (inf where they touch none); why: per grasp, "" when ok, else "slanted" (a
    pad's patch has no face it conforms to), "inside" (a pad starts inside the
    part), "off" (a pad first meets the part off the width gripped, or misses
    it) or "short" (too little of the pads bears on it).
    """

    ok: NDArray[np.bool_]
    centre: NDArray[np.float64]
    r_eff: NDArray[np.float64]
    overlap: NDArray[np.float64]
    line: NDArray[np.bool_]
    curved: NDArray[np.bool_]
    slant_deg: NDArray[np.float64]
    why: tuple[str, ...]


def pad_patches(
    mesh: trimesh.Trimesh, tool: ParallelJawTool, T: NDArray[np.float64], w: NDArray[np.float64]
) -> PadPatches:
    """Where the pads of each grasp ``T`` (n, 4, 4) T_part_tcp, gripping ``w`` (n,)
    wide, hold the part (``PadPatches``).

    Each pad closes from the jaws' opening towards the TCP along the grasp axis; a
    grid of points over its face (``PAD_POINTS``, each a cell's centre) meets the
    part where it first does from outside (a bore or pocket between the pads is
    never touched). A pad point that starts inside the part is a miss. The pad
    stops at its first contact and gives by the pads' compliance
    (``pads.py``): its patch is the points touching within
    ``PAD_COMPLIANCE_M`` of it, and it bears where the face under a patch point is
    off square to the axis by no more than ``max_slant_deg`` (the misfit over the
    patch the grasp needs within the compliance); steeper faces in the patch (the
    next facets of a round part) touch the rubber but bear nothing, except that a
    pad bearing on no face bears on a ridge between facets sloping away either
    side (``ridge_points``), square to it. The pads hold
    when each pad bears somewhere, each pad's contact is ``w``/2 from the TCP (to
    ``OFF_M``, or the compliance outwards: a tilted face rises towards a pad's
    edge) and nothing under the pad's whole face stands prouder than the
    compliance (``_proud``, exact: between the points or past the last ones), and
    the points both pads bear on span ``MIN_OVERLAP_M``: along the
    fingers, or across the pads for a line contact (the pads on a rod or a tube,
    whose surface curves away from the contact line: the rows of pad points
    either side of it touch the part farther off). r_eff is the mean distance of
    the bearing points from their middle, at most the whole pad's
    (``pad_r_eff``); for a line contact it is measured along the line alone (the
    round surface a faceted mesh stands for touches the pad only along it, the
    facet's width is no contact) and at most half the width gripped
    (``torsion_lever`` says why)."""
    n = len(T)
    off = pad_offsets(tool.pad_width_m, tool.pad_length_m)
    half = 0.5 * np.array([tool.approach_width_m(float(v)) for v in w])
    touch, depth, facing, inside = _close_pads(mesh, tool, T, half, off)
    depth = np.where(touch, depth, -np.inf)
    contact = depth.max(axis=2)  # (2, n) each pad's first contact, from the TCP plane
    patch = touch & (depth >= contact[:, :, None] - PAD_COMPLIANCE_M)
    bears = patch & (facing >= np.cos(np.radians(max_slant_deg())))
    ridge = _ridges(depth, facing, patch, bears, w)
    bears |= ridge
    facing = np.where(ridge, 1.0, facing)  # a ridge pushes back square to the pad
    slant = _slants(facing, patch, bears)
    why = np.full(n, "", dtype=object)
    rise = contact - 0.5 * w[None]
    why[((rise > PAD_COMPLIANCE_M + OFF_M) | (rise < -OFF_M)).any(axis=0)] = "off"
    why[_proud(mesh, tool, T, half, contact).any(axis=0)] = "off"
    why[inside.any(axis=(0, 2))] = "inside"
    why[(patch.any(axis=2) & ~bears.any(axis=2)).any(axis=0)] = "slanted"
    out = PadPatches(np.zeros(n, dtype=bool), np.zeros((n, 3)), np.zeros(n), np.zeros(n),
                     np.zeros(n, dtype=bool), np.zeros(n, dtype=bool), slant, ())  # fmt: skip
    both = bears[0] & bears[1]
    grid = (2, *PAD_POINTS)
    # The line is where a pad bears (the rows beside it, in the patch or not, touch
    # the part farther off), or its whole patch where it bears nowhere (a facet
    # between two rows of points: the shifted retry of ``search``).
    line = np.where(bears.any(axis=2, keepdims=True), bears, patch)
    for i in np.flatnonzero(patch.any(axis=2).all(axis=0)).tolist():
        t, p = touch[:, i].reshape(grid), line[:, i].reshape(grid)
        out.curved[i] = _curves_away(t[0], p[0]) and _curves_away(t[1], p[1])
    for i in range(n):
        if why[i] == "" and both[i].any():
            _summarise(tool, T[i], float(w[i]), off[both[i]], out, i)
        if why[i] == "" and not out.ok[i]:
            why[i] = "short"
    return out._replace(why=tuple(str(v) for v in why))


def _ridges(
    depth: NDArray[np.float64],
    facing: NDArray[np.float64],
    patch: NDArray[np.bool_],
    bears: NDArray[np.bool_],
    w: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """(2, n, k) the points of each pad that touches the part but bears on no face
    where it bears on a ridge (``ridge_points``)."""
    out = np.zeros(depth.shape, dtype=bool)
    for side, i in zip(*np.nonzero(patch.any(axis=2) & ~bears.any(axis=2)), strict=True):
        out[side, i] = ridge_points(
            depth[side, i].reshape(PAD_POINTS), facing[side, i].reshape(PAD_POINTS), float(w[i])
        ).ravel()
    return out


def _proud(
    mesh: trimesh.Trimesh,
    tool: ParallelJawTool,
    T: NDArray[np.float64],
    half: NDArray[np.float64],
    contact: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """(2, n) whether the part enters the slab under each pad's whole face from its
    open position ``half`` (n,) to ``PAD_COMPLIANCE_M`` beyond its first contact at
    the pad's points, ``contact`` (2, n) from the TCP plane (coal on the real mesh):
    a surface the points miss (a step between them, a slope under the pad's edge)
    that the pad meets first and its rubber cannot take up."""
    model = bvh(mesh)
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    out = np.zeros(contact.shape, dtype=bool)
    for side, s in enumerate((1.0, -1.0)):
        for i in np.flatnonzero(np.isfinite(contact[side])).tolist():
            lo = float(contact[side, i]) + PAD_COMPLIANCE_M
            if lo >= half[i]:
                continue
            box = coal.Box(half[i] - lo, tool.pad_width_m, tool.pad_length_m)
            pose = T[i].copy()
            pose[:3, 3] += s * 0.5 * (lo + half[i]) * T[i, :3, 0]
            res.clear()
            out[side, i] = coal.collide(model, coal.Transform3s(), box, transform3s(pose), req, res)
    return out


def _slants(
    facing: NDArray[np.float64], patch: NDArray[np.bool_], bears: NDArray[np.bool_]
) -> NDArray[np.float64]:
    """(n,) ``PadPatches.slant_deg`` from the (2, n, k) cosines of the faces under the
    pad points, the points in each pad's patch and those bearing."""
    deg = np.degrees(np.arccos(np.clip(facing, -1.0, 1.0)))
    worst_bearing = np.where(bears, deg, -np.inf).max(axis=2)
    least_touched = np.where(patch, deg, np.inf).min(axis=2)
    per_pad = np.where(bears.any(axis=2), worst_bearing, least_touched)  # (2, n)
    return np.asarray(np.where(patch.any(axis=(0, 2)), per_pad.max(axis=0), np.inf))


def _summarise(
    tool: ParallelJawTool,
    T: NDArray[np.float64],
    w: float,
    pts: NDArray[np.float64],
    out: PadPatches,
    i: int,
) -> None:
    """One grasp's contact: its span, centre and torsion radius written into ``out``
    at ``i``, and whether the pads hold there (``out.curved`` known). pts: (m, 2) the
    pad points both pads touch (``pad_offsets``)."""
    ny, nz = PAD_POINTS
    cell, pitch = tool.pad_length_m / nz, tool.pad_width_m / ny
    rows = np.unique(np.round(pts[:, 1] / cell, 3))
    cols = np.unique(np.round(pts[:, 0] / pitch, 3))
    out.overlap[i] = len(rows) * cell
    mid = pts.mean(axis=0)
    out.centre[i] = T[:3, 3] + mid[0] * T[:3, 1] + mid[1] * T[:3, 2]
    full = pad_r_eff(tool)
    out.r_eff[i] = min(float(np.linalg.norm(pts - mid, axis=1).mean()), full)
    out.ok[i] = out.overlap[i] >= MIN_OVERLAP_M - 1e-9
    if out.ok[i] or len(cols) * pitch < MIN_OVERLAP_M - 1e-9:
        return
    if out.curved[i]:
        out.line[i] = out.ok[i] = True
        along = float(np.abs(pts[:, 0] - mid[0]).mean())  # the line's spread alone
        out.r_eff[i] = min(along, full, 0.5 * w)


def _curves_away(touch: NDArray[np.bool_], patch: NDArray[np.bool_]) -> bool:
    """Whether one pad's ``patch`` (ny, nz) (the points it bears on) is a line across
    the pad whose surface curves away along the fingers: the rows of pad points just
    before and after it, in its columns, meet the part farther off (not past an
    edge, nor beyond the pad)."""
    rows = np.flatnonzero(patch.any(axis=0))
    cols = np.flatnonzero(patch.any(axis=1))
    lo, hi = int(rows.min()), int(rows.max())
    if lo == 0 or hi == patch.shape[1] - 1 or hi - lo + 1 != len(rows):
        return False
    return bool(touch[cols, lo - 1].all() and touch[cols, hi + 1].all())


def torsion_lever(
    part_centroid: NDArray[np.float64],
    centre: NDArray[np.float64],
    axis: NDArray[np.float64],
    line: NDArray[np.bool_],
) -> NDArray[np.float64]:
    """(n,) the lever (m) of the weight's torque the pads' friction must hold, from
    the part's centroid (3,) and each contact's ``centre`` (n, 3) and grasp
    ``axis`` (n, 3): about the grasp axis through the contact; for a line contact
    the whole distance to it, since a line is a hinge for tilting about itself
    that only the pads' friction, half the width apart, resists (so ``r_eff`` of
    a line is at most half the width gripped)."""
    d = centre - part_centroid
    about_axis = np.linalg.norm(cross3(d, axis), axis=1)
    return np.where(line, np.linalg.norm(d, axis=1), about_axis)


def _close_pads(
    mesh: trimesh.Trimesh,
    tool: ParallelJawTool,
    T: NDArray[np.float64],
    half: NDArray[np.float64],
    off: NDArray[np.float64],
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Each pad point of each grasp closing from the open pad (``half`` (n,) from the
    TCP) inwards over the opening's half: (touch, depth, facing, inside), each
    (2, n, k) for the pad on +x then −x. touch: its first surface met faces it;
    depth: along the pad's outward side, from the TCP plane; facing: the cosine
    between the axis and that face's normal (1 where none is met); inside: the
    first surface met faces away (the pad starts inside the part)."""
    n, k = len(T), len(off)
    x, y, z, c = T[:, :3, 0], T[:, :3, 1], T[:, :3, 2], T[:, :3, 3]
    touch = np.zeros((2, n, k), dtype=bool)
    depth = np.full((2, n, k), -np.inf)
    facing_cos = np.ones((2, n, k))
    inside = np.zeros((2, n, k), dtype=bool)
    # Only the triangles near the pads are tested (the open pads are free of the
    # part: the self-clearance check).
    tris = mesh.triangles
    t_lo, t_hi = tris.min(axis=1), tris.max(axis=1)
    normals = mesh.face_normals
    corner = np.array([[a, b, e] for a in (-1, 1) for b in (-1, 1) for e in (-1, 1)], float)
    # The same box's half on one side of the TCP plane: where that pad's points travel.
    halves = [np.column_stack([s * np.maximum(corner[:, 0], 0.0), corner[:, 1:]])
              for s in (1.0, -1.0)]  # fmt: skip
    for i in range(n):
        reach = np.array([half[i] + 1e-3, 0.5 * tool.pad_width_m, 0.5 * tool.pad_length_m])
        frame = np.stack([x[i], y[i], z[i]])
        box = c[i] + (corner * reach) @ frame
        near = np.flatnonzero(
            np.all(t_lo <= box.max(axis=0) + 1e-6, axis=1)
            & np.all(t_hi >= box.min(axis=0) - 1e-6, axis=1)
        )
        if not len(near):
            continue
        for side, s in enumerate((1.0, -1.0)):
            # Only the near triangles this pad's points can meet, in the same order.
            slab = c[i] + (halves[side] * reach) @ frame
            mine = near[
                np.all(t_lo[near] <= slab.max(axis=0) + 1e-6, axis=1)
                & np.all(t_hi[near] >= slab.min(axis=0) - 1e-6, axis=1)
            ]
            if not len(mine):
                continue
            out = s * x[i]
            start = c[i] + half[i] * out + off[:, :1] * y[i] + off[:, 1:] * z[i]
            t, tri = segment_first_hits(tris[mine], start, -out, half[i])
            hit = np.isfinite(t)
            facing = normals[mine][tri[hit]] @ out
            touch[side, i, hit] = facing > 0.0
            inside[side, i, hit] = facing <= 0.0
            depth[side, i, hit] = half[i] - t[hit]
            facing_cos[side, i, hit] = facing
    return touch, depth, facing_cos, inside
