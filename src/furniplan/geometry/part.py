"""``Part``: one rigid piece of furniture and the geometry planning needs of it."""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.holes import Hole

if TYPE_CHECKING:
    import trimesh


@dataclass(frozen=True, eq=False)
class PlanarFace:
    """A flat region of a part's surface: coplanar, adjacent triangles grouped.

    All coordinates are in the part frame, metres.

    normal: (3,) float, unit outward normal.
    area_m2: float, area of the region.
    centroid: (3,) float, area centroid of the region.
    outline: (k, 3) float, the region's outer boundary as a closed polygon
        (first vertex not repeated), counter-clockwise seen from outside.
    """

    normal: NDArray[np.float64]
    area_m2: float
    centroid: NDArray[np.float64]
    outline: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Part:
    """One part of an assembly, at its final (assembled) pose.

    name: unique name (from the file name or body name).
    source: the file the part came from.
    mesh: the part's surface in the part frame, metres. The part frame is fixed
        to the body: its origin at the volume centroid, its axes those of the
        world when the part was loaded. Turning the assembly moves the frame with
        the body; the mesh is never rewritten. A part read back from the cache
        holds a ``StoredMesh`` of the same arrays (``blueprint/stored.py``).
    T_world_part: (4, 4) float, the final pose, a full rigid transform; maps
        part to world coordinates.
    volume_m3: enclosed volume (or the convex hull's, see ``volume_method``).
    thickness_m: the smallest extent of the part's oriented bounding box.
    axes: (3, 3) float, the part's own principal axes as rows (world frame, at
        the final pose), from its oriented bounding box.
    planar_faces: the flat regions of the surface, largest first.
    watertight: whether the mesh is closed and consistently wound.
    volume_method: how volume and centroid were obtained ("mesh", "repaired
        mesh", "shell" (an open mesh closed as a shell, ``open_mesh.py``) or
        "convex hull").
    holes: the holes the file's mesh had (world frame at load), each closed by a
        fan or by the shell; () for a closed mesh.
    """

    name: str
    source: str
    mesh: trimesh.Trimesh
    T_world_part: NDArray[np.float64]
    volume_m3: float
    thickness_m: float
    axes: NDArray[np.float64]
    planar_faces: tuple[PlanarFace, ...]
    watertight: bool
    volume_method: str
    holes: tuple[Hole, ...] = ()

    @property
    def centroid(self) -> NDArray[np.float64]:
        """(3,) float, the volume centroid in the world frame, metres."""
        return self.T_world_part[:3, 3]

    @cached_property
    def world_axes_vertices(self) -> NDArray[np.float64]:
        """(n, 3) float, the mesh's vertices turned to the world's axes at the final pose,
        about the part's origin (add ``centroid`` for world coordinates). Read only."""
        vertices = np.asarray(self.mesh.vertices, dtype=float)
        R = self.T_world_part[:3, :3]
        turned = vertices if np.array_equal(R, np.eye(3)) else vertices @ R.T
        out = turned.copy() if turned is vertices else turned
        out.flags.writeable = False
        return out

    @cached_property
    def bounds(self) -> NDArray[np.float64]:
        """(2, 3) float, world-frame axis-aligned bounds at the final pose. Read only."""
        v = self.world_axes_vertices
        out = np.array([v.min(axis=0), v.max(axis=0)]) + self.centroid
        out.flags.writeable = False
        return out

    def moved(self, T: NDArray[np.float64]) -> Part:
        """The part moved rigidly by ``T`` (4, 4, world frame): ``T @ T_world_part``.

        The same mesh and planar faces (part frame); ``axes`` (world frame) turned.
        """
        T = np.asarray(T, dtype=float)
        return replace(self, T_world_part=T @ self.T_world_part, axes=self.axes @ T[:3, :3].T)

    @property
    def world_mesh(self) -> trimesh.Trimesh:
        """A copy of the mesh at the final pose in world coordinates."""
        return self.mesh.copy().apply_transform(self.T_world_part)
