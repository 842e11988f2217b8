"""The replay's nearest face answers as trimesh's ``closest_point`` does."""

from __future__ import annotations

import numpy as np
import trimesh

from furniplan.sim.nearest_face import nearest_face


def _meshes() -> list[trimesh.Trimesh]:
    return [
        trimesh.creation.box(extents=(0.4, 0.3, 0.018)),
        trimesh.creation.cylinder(radius=0.02, height=0.7, sections=20),
        trimesh.creation.icosphere(subdivisions=2, radius=0.1),
        trimesh.creation.annulus(r_min=0.05, r_max=0.08, height=0.02, sections=16),
    ]


def test_nearest_face_is_trimesh_closest_point() -> None:
    rng = np.random.default_rng(3)
    for mesh in _meshes():
        lo, hi = mesh.bounds
        points = rng.uniform(lo - 0.05, hi + 0.05, size=(200, 3))
        # Points on the surface, on edges and at corners: where faces tie.
        points = np.concatenate([points, mesh.vertices[:20], mesh.triangles_center[:20],
                                 mesh.vertices[mesh.edges[:20]].mean(axis=1)])  # fmt: skip
        _, distance, face = trimesh.proximity.closest_point(mesh, points)
        for p, d, f in zip(points, distance, face, strict=True):
            got_d, got_f = nearest_face(mesh.triangles, mesh.face_normals, p)
            assert got_d == d
            if got_f != f:  # faces as near (a corner's): trimesh's pick hangs on its tree
                near = trimesh.triangles.closest_point(mesh.triangles[[got_f]], p[None])
                assert np.linalg.norm(near[0] - p) == d
