"""Assembly orientations: the stable resting poses to try, and rotating an assembly.

The paper assembled its table upside down by hand ("CAD models that must be
rotated" is one of its limits); with ``orientation="auto"`` the planner tries
the as-is pose first and then the resting poses of the assembly's convex hull,
most probable first.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.geometry.assembly import Assembly
from furniplan.geometry.part import Part, PlanarFace
from furniplan.geometry.poses import make_pose

_SAME_ROTATION = 1.0e-6


def recentred(assembly_bounds: NDArray[np.float64]) -> NDArray[np.float64]:
    """(4, 4) translation putting bounds (2, 3) centred on x = y = 0, resting on z = 0."""
    lo, hi = assembly_bounds
    return make_pose(translation=np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]]))


def _hull_points(assembly: Assembly) -> NDArray[np.float64]:
    return np.concatenate([p.world_mesh.convex_hull.vertices for p in assembly.parts])


def resting_transform(assembly: Assembly, rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """(4, 4) ``T_world_assembly``: ``rotation`` (3, 3), then re-centred on the floor."""
    pts = _hull_points(assembly) @ np.asarray(rotation, dtype=float).T
    T = recentred(np.array([pts.min(axis=0), pts.max(axis=0)]))
    return T @ make_pose(rotation)


def resting_poses(assembly: Assembly, max_poses: int = 8) -> list[NDArray[np.float64]]:
    """Up to ``max_poses`` (4, 4) ``T_world_assembly``: as-is first, then stable poses.

    Stable poses are those of the convex hull of all parts (trimesh), most
    probable first; each is re-centred on the floor.
    """
    hull = trimesh.convex.convex_hull(_hull_points(assembly))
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


def _rotate_part(part: Part, T: NDArray[np.float64]) -> Part:
    """The part moved by ``T`` (4, 4); its frame keeps the world's axes (``Part`` convention)."""
    M = T @ part.T_world_part
    R_mesh = M[:3, :3]
    R = T[:3, :3]
    mesh = part.mesh.copy()
    mesh.apply_transform(make_pose(R_mesh))
    faces = tuple(
        PlanarFace(
            normal=f.normal @ R_mesh.T,
            area_m2=f.area_m2,
            centroid=f.centroid @ R_mesh.T,
            outline=f.outline @ R_mesh.T,
        )
        for f in part.planar_faces
    )
    return dataclasses.replace(
        part,
        mesh=mesh,
        T_world_part=make_pose(translation=M[:3, 3]),
        axes=part.axes @ R.T,
        planar_faces=faces,
    )


def rotate_assembly(assembly: Assembly, T_world_assembly: NDArray[np.float64]) -> Assembly:
    """The assembly moved rigidly by ``T_world_assembly`` (4, 4), then re-centred on the floor.

    With a ``T_world_assembly`` from ``resting_transform`` (as a plan records)
    the re-centring is a no-op, so parts land exactly where the plan has them.
    """
    T = np.asarray(T_world_assembly, dtype=float)
    parts = tuple(_rotate_part(p, T) for p in assembly.parts)
    moved = dataclasses.replace(assembly, parts=parts, T_world_cad=T @ assembly.T_world_cad)
    shift = recentred(moved.bounds)
    if np.abs(shift[:3, 3]).max() < 1e-9:
        return moved
    parts = tuple(_rotate_part(p, shift) for p in moved.parts)
    return dataclasses.replace(moved, parts=parts, T_world_cad=shift @ moved.T_world_cad)
