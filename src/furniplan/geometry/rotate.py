"""Rotating an assembly rigidly onto another resting pose, re-centred on the floor.

Poses change, meshes keep their shape: a part's frame keeps the world's axes
(the ``Part`` convention), so its mesh is turned with it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.assembly import Assembly
from furniplan.geometry.part import Part, PlanarFace
from furniplan.geometry.poses import make_pose


def recentred(assembly_bounds: NDArray[np.float64]) -> NDArray[np.float64]:
    """(4, 4) translation putting bounds (2, 3) centred on x = y = 0, resting on z = 0."""
    lo, hi = assembly_bounds
    return make_pose(translation=np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]]))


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

    With a ``T_world_assembly`` from ``sequence.orientation.resting_transform`` (as a plan records)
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
