"""Assembly orientations: the stable resting poses to try.

The paper assembled its table upside down by hand ("CAD models that must be
rotated" is one of its limits); with ``orientation="auto"`` the planner tries
the as-is pose first and then the resting poses of the assembly's convex hull,
most probable first.
"""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.geometry.assembly import Assembly
from furniplan.geometry.poses import make_pose

_SAME_ROTATION = 1.0e-6


def recentred(assembly_bounds: NDArray[np.float64]) -> NDArray[np.float64]:
    """(4, 4) translation putting bounds (2, 3) centred on x = y = 0, resting on z = 0."""
    lo, hi = assembly_bounds
    return make_pose(translation=np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]]))


def _hull_points(assembly: Assembly) -> NDArray[np.float64]:
    return np.concatenate([p.world_mesh.convex_hull.vertices for p in assembly.parts])


def resting_transform(assembly: Assembly, rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """(4, 4) ``T_world_assembly``: ``rotation`` (3, 3), then re-centred on the floor
    (``assembly.transformed`` of it rests centred on the floor)."""
    pts = _hull_points(assembly) @ np.asarray(rotation, dtype=float).T
    T = recentred(np.array([pts.min(axis=0), pts.max(axis=0)]))
    return T @ make_pose(rotation)


def resting_poses(assembly: Assembly, max_poses: int = 8) -> list[NDArray[np.float64]]:
    """Up to ``max_poses`` (4, 4) ``T_world_assembly``: as-is first, then stable poses.

    Stable poses are those of the convex hull of all parts (trimesh), most
    probable first; each is re-centred on the floor.
    """
    hull = trimesh.convex.convex_hull(_hull_points(assembly))
    # A sliver of the hull gives trimesh a root of a tiny negative number: its pose's
    # probability is NaN (the same poses, in the same order, either way).
    with np.errstate(invalid="ignore"):
        transforms, _ = trimesh.poses.compute_stable_poses(hull)
    out = [resting_transform(assembly, np.eye(3))]
    seen = [np.eye(3)]
    for T in transforms:
        R = np.asarray(T, dtype=float)[:3, :3]
        if any(np.abs(R - S).max() < _SAME_ROTATION for S in seen):
            continue
        seen.append(R)
        out.append(resting_transform(assembly, R))
        if len(out) >= max_poses:
            break
    return out


def pose_name(T_world_assembly: NDArray[np.float64]) -> str:
    """A resting pose in words: "as-is", "upside down", "on its side (CAD -y up)"."""
    up = np.asarray(T_world_assembly, dtype=float)[:3, :3].T @ np.array([0.0, 0.0, 1.0])
    k = int(np.argmax(np.abs(up)))
    if abs(up[k]) < 0.99:
        return "turned (CAD ({:+.2f}, {:+.2f}, {:+.2f}) up)".format(*up)
    if k == 2:
        return "as-is" if up[2] > 0 else "upside down"
    return f"on its side (CAD {'+' if up[k] > 0 else '-'}{'xyz'[k]} up)"
