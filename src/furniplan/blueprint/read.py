"""Reading one mesh file into its bodies, in the file's own coordinates and units.

Every failure of the underlying readers becomes a ``BlueprintError`` naming the
file: trimesh's own exceptions never reach the user.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from furniplan.blueprint.mesh_files import MESH_EXTENSIONS, is_mesh_file
from furniplan.blueprint.stl import read_stl
from furniplan.errors import BlueprintError

__all__ = ["MESH_EXTENSIONS", "Body", "is_mesh_file", "read_bodies"]


@dataclass(frozen=True, eq=False)
class Body:
    """One mesh found in a file.

    name: the solid, node or object name in the file ("" when it has none).
    mesh: the triangles in file coordinates and units, vertices not merged.
    """

    name: str
    mesh: trimesh.Trimesh


def read_bodies(path: Path) -> tuple[Body, ...]:
    """The bodies of the mesh file at ``path``, each with its scene transform applied."""
    if _suffix(path) == ".stl":
        bodies = tuple(
            Body(solid.name, _triangle_soup(solid.triangles)) for solid in read_stl(path)
        )
    else:
        bodies = _read_scene(path)
    if not bodies or all(len(b.mesh.faces) == 0 for b in bodies):
        raise BlueprintError(
            f"{path}: the file holds no triangles (an empty mesh). Export the part as a solid mesh."
        )
    return bodies


def _suffix(path: Path) -> str:
    return path.suffix.lower()


def _triangle_soup(triangles: np.ndarray) -> trimesh.Trimesh:
    """A mesh of (n, 3, 3) triangle corners, one vertex per corner."""
    faces = np.arange(3 * len(triangles), dtype=np.int64).reshape(-1, 3)
    return trimesh.Trimesh(vertices=triangles.reshape(-1, 3), faces=faces, process=False)


def _read_scene(path: Path) -> tuple[Body, ...]:
    ext = _suffix(path)
    if ext == ".3mf" and "3mf" not in trimesh.available_formats():
        raise BlueprintError(
            f"{path}: reading 3MF needs the 'lxml' package, which is not installed. "
            "Install it (pip install lxml) or export the part as STL."
        )
    # OBJ objects ('o' lines) are bodies; trimesh merges them unless told not to.
    options: dict[str, Any] = (
        {"split_objects": True, "group_material": False} if ext == ".obj" else {}
    )
    try:
        scene = trimesh.load_scene(path, process=False, **options)
        bodies = []
        for node in sorted(scene.graph.nodes_geometry):
            transform, geometry_name = scene.graph[node]
            geometry = scene.geometry.get(geometry_name)
            if not isinstance(geometry, trimesh.Trimesh):
                continue  # points, lines: nothing to assemble
            transform = np.asarray(transform, dtype=float)
            if not np.isfinite(transform).all():
                raise BlueprintError(
                    f"{path}: node {node!r} has a NaN or infinite transform; re-export the file."
                )
            mesh = trimesh.Trimesh(
                vertices=np.asarray(geometry.vertices, dtype=float),
                faces=np.asarray(geometry.faces, dtype=np.int64).reshape(-1, 3),
                process=False,
            )
            if len(mesh.faces) and (mesh.faces.min() < 0 or mesh.faces.max() >= len(mesh.vertices)):
                raise BlueprintError(
                    f"{path}: body {node!r} has triangles referring to missing vertices; "
                    "the file is corrupt. Re-export it."
                )
            if not np.allclose(transform, np.eye(4)):
                mesh.apply_transform(transform)
            bodies.append(Body(str(node), mesh))
        return tuple(bodies)
    except BlueprintError:
        raise
    except Exception as exc:  # any reader failure, however trimesh words it
        reason = str(exc).strip().splitlines()[0][:200] if str(exc).strip() else type(exc).__name__
        raise BlueprintError(
            f"{path}: cannot read the file as {ext[1:].upper()} ({reason}). "
            "The file may be truncated or not what its extension says; re-export it."
        ) from exc
