"""``Part``: one rigid piece of furniture and the geometry planning needs of it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import NDArray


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
    mesh: the part's surface in the part frame, metres. The part frame has its
        origin at the volume centroid and the world's axes.
    T_world_part: (4, 4) float, the final pose; maps part to world coordinates.
    volume_m3: enclosed volume (or the convex hull's, see ``volume_method``).
    thickness_m: the smallest extent of the part's oriented bounding box.
    axes: (3, 3) float, the part's own principal axes as rows (world frame),
        from its oriented bounding box.
    planar_faces: the flat regions of the surface, largest first.
    watertight: whether the mesh is closed and consistently wound.
    volume_method: how volume and centroid were obtained ("mesh", "repaired
        mesh" or "convex hull").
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

    @property
    def centroid(self) -> NDArray[np.float64]:
        """(3,) float, the volume centroid in the world frame, metres."""
        return self.T_world_part[:3, 3]

    @property
    def bounds(self) -> NDArray[np.float64]:
        """(2, 3) float, world-frame axis-aligned bounds at the final pose."""
        return self.mesh.bounds + self.centroid

    @property
    def world_mesh(self) -> trimesh.Trimesh:
        """A copy of the mesh at the final pose in world coordinates."""
        return self.mesh.copy().apply_transform(self.T_world_part)
