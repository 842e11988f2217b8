"""Rays against a part's mesh for the jaw grasp search: the nearest and the
farthest hit ahead of each origin (trimesh's ray caster), and the nearest hit of
short segments against a few triangles (Möller–Trumbore, vectorised)."""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import NDArray

Hits = tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]


def first_hits(
    mesh: trimesh.Trimesh, origins: NDArray[np.float64], dirs: NDArray[np.float64]
) -> Hits:
    """(hit, ray, triangle) of each ray's nearest hit ahead of its origin (the
    triangle a ray starts on is not a hit)."""
    return first_and_last_hits(mesh, origins, dirs)[0]


def first_and_last_hits(
    mesh: trimesh.Trimesh, origins: NDArray[np.float64], dirs: NDArray[np.float64]
) -> tuple[Hits, ...]:
    """``first_hits``, and the same for each ray's farthest hit."""
    hit, ray, tri = mesh.ray.intersects_location(origins, dirs, multiple_hits=True)
    if not len(ray):
        none = np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        return none, none
    ahead = np.einsum("ij,ij->i", hit - origins[ray], dirs[ray])
    keep = ahead > 1e-7 * max(float(mesh.scale), 1e-9)
    hit, ray, tri, ahead = hit[keep], ray[keep], tri[keep], ahead[keep]
    out = []
    for key in (ahead, -ahead):
        order = np.lexsort((key, ray))
        first = order[np.r_[True, ray[order][1:] != ray[order][:-1]]] if len(order) else order
        out.append((hit[first], ray[first], tri[first]))
    return tuple(out)


def segment_first_hits(
    tris: NDArray[np.float64], origins: NDArray[np.float64], d: NDArray[np.float64], t_max: float
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """(t, triangle) of each ray's nearest hit of ``tris`` (m, 3, 3) from ``origins``
    (k, 3) along ``d`` (3,) within (0, t_max] (t inf where none; Möller–Trumbore)."""
    e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    pv = np.cross(d, e2)  # (m, 3)
    det = np.einsum("ij,ij->i", e1, pv)
    good = np.abs(det) > 1e-15
    inv = np.where(good, 1.0 / np.where(good, det, 1.0), 0.0)
    tv = origins[:, None] - tris[None, :, 0]  # (k, m, 3)
    u = np.einsum("kmj,mj->km", tv, pv) * inv
    qv = np.cross(tv, e1[None])
    v = (qv @ d) * inv
    t = np.einsum("kmj,mj->km", qv, e2) * inv
    ok = good & (u >= -1e-9) & (v >= -1e-9) & (u + v <= 1.0 + 1e-9) & (t > 1e-9) & (t <= t_max)
    t = np.where(ok, t, np.inf)
    tri = np.argmin(t, axis=1)
    return t[np.arange(len(t)), tri], tri
