"""Obstacles given to an arm's queries as (coal geometry, world pose), and the
cache of their posed bounding spheres and coal transforms."""

from __future__ import annotations

from collections.abc import Sequence

import coal
import numpy as np
from numpy.typing import ArrayLike, NDArray

MeshPose = tuple[coal.CollisionGeometry, NDArray[np.float64]]
"""A caller's obstacle: a coal geometry and its (4, 4) pose in the world."""

_MESH_CACHE_SIZE = 4096


class MeshPoseCache:
    """Posed obstacles by (id of geometry, pose bytes): (geometry, world bounding
    sphere centre and radius, coal transform)."""

    def __init__(self) -> None:
        self._cache: dict[
            tuple[int, bytes],
            tuple[coal.CollisionGeometry, NDArray[np.float64], float, coal.Transform3s],
        ] = {}

    def posed(
        self, meshes: Sequence[MeshPose]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], list[coal.Transform3s]]:
        """The meshes' bounding spheres in the world, centres (k, 3) and radii (k,), and
        their coal transforms; each kept by geometry and pose (the same obstacles are
        asked about configuration after configuration)."""
        centres = np.empty((len(meshes), 3))
        radii = np.empty(len(meshes))
        tfs = []
        cache = self._cache
        for k, (geom, T_mesh) in enumerate(meshes):
            T_mesh = np.asarray(T_mesh, dtype=float)
            key = (id(geom), T_mesh.tobytes())
            entry = cache.get(key)
            if entry is None or entry[0] is not geom:
                if geom.aabb_radius < 0.0:
                    geom.computeLocalAABB()
                centre = T_mesh[:3, :3] @ np.array(geom.aabb_center, dtype=float) + T_mesh[:3, 3]
                if len(cache) >= _MESH_CACHE_SIZE:
                    cache.clear()
                entry = cache[key] = (geom, centre, float(geom.aabb_radius), coal_transform(T_mesh))
            centres[k] = entry[1]
            radii[k] = entry[2]
            tfs.append(entry[3])
        return centres, radii, tfs


def coal_transform(T: ArrayLike) -> coal.Transform3s:
    """The coal transform of a (4, 4) pose."""
    T = np.asarray(T, dtype=float)
    return coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))
