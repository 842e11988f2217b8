"""Where a tool meets the part it picks: the replay's pick checks.

A cup must sit on the part's surface with its axis along the inward normal;
jaws must close on two faces from outside, each pad bearing on faces it
conforms to (the planner's pad model, ``furniplan.grasps.jaws.pads``). Both
answers are (mm, deg) misses the replay compares with its tolerances.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from furniplan.grasps.jaws.pads import (
    PAD_COMPLIANCE_M,
    PAD_POINTS,
    max_slant_deg,
    pad_offsets,
    ridge_points,
)
from furniplan.sim.nearest_face import nearest_face

if TYPE_CHECKING:
    import trimesh


def pose_error(T_a: NDArray[np.float64], T_b: NDArray[np.float64]) -> tuple[float, float]:
    """(position mm, rotation deg) between two poses."""
    dp = float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])) * 1e3
    R = T_a[:3, :3].T @ T_b[:3, :3]
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    return dp, float(np.degrees(np.arccos(c)))


def cup_on_surface(mesh: trimesh.Trimesh, T_part_tcp: NDArray[np.float64]) -> tuple[float, float]:
    """(mm, deg) by which a cup at ``T_part_tcp`` misses the part's surface: the cup
    centre's distance from the mesh, and the tool axis's angle from the inward normal
    of the face nearest it."""
    normals = np.asarray(mesh.face_normals)
    distance, face = nearest_face(np.asarray(mesh.triangles), normals, T_part_tcp[:3, 3])
    inward = -normals[face]
    c = float(np.clip(inward @ T_part_tcp[:3, 2], -1.0, 1.0))
    return distance * 1e3, float(np.degrees(np.arccos(c)))


def jaws_on_surface(
    mesh: trimesh.Trimesh,
    T_part_tcp: NDArray[np.float64],
    opening_m: float,
    pad_m: tuple[float, float] | None = None,
) -> tuple[float, float]:
    """(mm, deg) by which jaws open ``opening_m`` and closing at ``T_part_tcp`` miss the
    part. Each pad closes from half the opening towards the TCP along the grasp axis
    and stops at the first surface it meets from outside (a bore or pocket between
    the pads is never touched), giving by the pads' compliance: it touches the part
    at the points within ``PAD_COMPLIANCE_M`` of its first contact, and bears where
    the face there is off square to the axis by no more than ``max_slant_deg``, or,
    bearing on no such face, on a ridge between facets (``ridge_points``). The
    miss is how far beyond the open pad the part goes where the pad starts inside
    it (inf where a pad meets nothing); the angle is how far beyond what the pads
    conform to the faces a pad touches are off square, where it bears on none (0
    where both pads bear).

    pad_m: (width, length) of the pads (across the grasp axis in TCP y, along the
    fingers in TCP z); each pad then closes at a grid of ``PAD_POINTS`` over
    its face, not only on the axis through the TCP: a pad may hold the part with
    part of its face (its tips on a part thinner than the pads)."""
    x, y, z, c = T_part_tcp[:3, 0], T_part_tcp[:3, 1], T_part_tcp[:3, 2], T_part_tcp[:3, 3]
    half = 0.5 * opening_m
    offsets = np.zeros((1, 2)) if pad_m is None else pad_offsets(*pad_m)
    miss, angle = 0.0, 0.0
    for d in (x, -x):
        # Each pad point's first contact (distance from the TCP plane) and its face's cos.
        depth, cosine = np.full(len(offsets), -np.inf), np.ones(len(offsets))
        points = c + offsets[:, :1] * y + offsets[:, 1:] * z
        rays = np.broadcast_to(d, points.shape)
        hit, ray, tri = mesh.ray.intersects_location(points, rays, multiple_hits=True)
        ray = np.asarray(ray, dtype=np.int64)
        t_all = np.einsum("ij,j->i", np.asarray(hit, dtype=float).reshape(-1, 3) - points[ray], d)
        for k in range(len(points)):
            mine = (ray == k) & (t_all > 1e-9)
            t, tri_k = t_all[mine], np.asarray(tri)[mine]
            order = np.argsort(t)
            t, tri_k = t[order], tri_k[order]
            facing = mesh.face_normals[tri_k] @ d  # > 0: the surface faces the closing pad
            inside = np.flatnonzero(t <= half)
            if len(inside) and facing[inside[-1]] > 0.0:
                j = int(inside[-1])
                depth[k], cosine[k] = float(t[j]), float(min(abs(facing[j]), 1.0))
                continue
            beyond = np.flatnonzero(t > half)
            if len(inside) or (len(beyond) and facing[beyond[0]] > 0.0):
                # The pad starts inside the part: by how far it goes on beyond the pad.
                if not len(beyond):
                    return math.inf, 90.0
                miss = max(miss, float(t[beyond[0]] - half) * 1e3)
        if not np.isfinite(depth).any():
            if pad_m is None and miss > 0.0:
                continue
            return math.inf, 90.0
        patch = depth >= depth.max() - PAD_COMPLIANCE_M
        off_square = float(np.degrees(np.arccos(cosine[patch])).min()) - max_slant_deg()
        if off_square > 0.0 and pad_m is not None:
            width = 2.0 * float(depth.max())  # the pads close symmetrically about the TCP
            if ridge_points(depth.reshape(PAD_POINTS), cosine.reshape(PAD_POINTS), width).any():
                off_square = 0.0  # the pad bears on a ridge, square to it
        angle = max(angle, max(0.0, off_square))
    return miss, angle
