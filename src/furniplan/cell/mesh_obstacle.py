"""An obstacle of a cell file given as a mesh: a file (``mesh: column.stl``, its path
relative to the cell file, in ``units`` m or mm) or, as a plan's cell record writes
it, the mesh itself (``mesh: {vertices_m, faces}``, metres), placed by ``centre_m``
(where the mesh's own origin goes, default the world's) and ``yaw_deg``.

The planner goes round its box cover (``geometry.mesh_cover``); the checker and
MuJoCo use the mesh. Refused, naming ``obstacles[k].mesh`` and the file: a file that
cannot be read or holds no triangles, a non-finite vertex, more than ``MAX_FACES``
triangles, a mesh standing in an arm's base or pedestal.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from furniplan.errors import BlueprintError
from furniplan.robot.workcell import MeshObstacle, Obstacle, yawed

if TYPE_CHECKING:
    import trimesh

MAX_FACES = 20_000
"""A mesh obstacle's triangles at most: plan.json carries them all."""
UNITS = {"m": 1.0, "mm": 1e-3}


class Reader(Protocol):
    """What this reader uses of the cell file's reader: its errors."""

    def fail(self, where: str, text: str) -> Exception: ...


Pedestal = tuple[str, NDArray[np.float64], float, float]
"""An arm's pedestal: (arm, its base pose (4, 4), radius, height below the base), m."""


def mesh_obstacle(
    reader: Reader,
    where: str,
    d: Mapping[str, Any],
    folder: Path | None,
    pedestals: list[Pedestal],
) -> MeshObstacle:
    """The mesh obstacle ``d`` (the cell file's ``obstacles[k]``, at ``where``)."""
    from furniplan.geometry.mesh_cover import box_cover

    at = f"{where}.mesh"
    mesh, what = _mesh(reader, at, d, folder)
    centre = tuple(float(v) for v in d.get("centre_m", (0.0, 0.0, 0.0)))
    T = yawed(centre, float(d.get("yaw_deg", 0.0)))
    name = str(d.get("name", where.replace("obstacles[", "obstacle ").rstrip("]")))
    for arm, T_base, radius, height in pedestals:
        if _meets_pedestal(mesh, T, T_base, radius, height):
            raise reader.fail(at, f"{what} stands in arm {arm}'s base or pedestal")
    cover = []
    for i, (lo, hi) in enumerate(box_cover(mesh)):
        T_box = T.copy()
        T_box[:3, 3] = T[:3, :3] @ (0.5 * (lo + hi)) + T[:3, 3]
        cover.append(Obstacle(f"{name} (cover {i})", T_box, 0.5 * (hi - lo)))
    vertices = np.asarray(mesh.vertices, dtype=float)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    return MeshObstacle(name, T, vertices, faces, tuple(cover))


def _mesh(
    reader: Reader, at: str, d: Mapping[str, Any], folder: Path | None
) -> tuple[trimesh.Trimesh, str]:
    """The mesh, in metres in its own frame, and how errors name it."""
    import trimesh  # only for a cell with a mesh: reading a plan needs none otherwise

    given = d["mesh"]
    if isinstance(given, Mapping):
        if "units" in d:
            raise reader.fail(f"{at[:-5]}.units", "only a mesh file has units (vertices_m: m)")
        vertices = np.asarray(given["vertices_m"], dtype=float).reshape(-1, 3)
        faces = np.asarray(given["faces"], dtype=np.int64).reshape(-1, 3)
        what = "the mesh"
        if len(faces) and (faces.max() >= len(vertices)):
            raise reader.fail(at, f"{what}: a face names vertex {int(faces.max())}, of "
                                  f"{len(vertices)}")  # fmt: skip
    else:
        path = Path(given) if folder is None else folder / given
        what = f"the mesh file {str(path)!r}"
        from furniplan.blueprint.read import read_bodies

        try:
            bodies = read_bodies(path)
        except BlueprintError as err:
            raise reader.fail(at, f"{what}: {_reason(err)}") from None
        except OSError as err:
            raise reader.fail(at, f"{what}: cannot read it ({err.strerror or err})") from None
        scale = UNITS[str(d.get("units", "m"))]
        soup = [np.asarray(b.mesh.triangles, dtype=float) for b in bodies]
        triangles = np.concatenate(soup) if soup else np.zeros((0, 3, 3))
        vertices = triangles.reshape(-1, 3) * scale
        faces = np.arange(len(vertices)).reshape(-1, 3)
    if not np.all(np.isfinite(vertices)):
        raise reader.fail(at, f"{what} has a vertex that is not a number (nan or inf)")
    mesh = trimesh.Trimesh(vertices, faces, process=True)
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) == 0:
        raise reader.fail(at, f"{what} holds no triangles")
    if len(mesh.faces) > MAX_FACES:
        raise reader.fail(
            at, f"{what} has {len(mesh.faces)} triangles, over the {MAX_FACES} a cell "
            "keeps: simplify it (the planner goes round it within a few centimetres)"
        )  # fmt: skip
    return mesh, what


def _reason(err: BlueprintError) -> str:
    """The reader's message without the file it names (the field's message does)."""
    text = str(err)
    return text.split(": ", 1)[1] if ": " in text else text


def _meets_pedestal(
    mesh: trimesh.Trimesh,
    T_world_mesh: NDArray[np.float64],
    T_world_base: NDArray[np.float64],
    radius: float,
    height: float,
) -> bool:
    """Whether the mesh, at ``T_world_mesh``, meets the pedestal under a base: a cylinder
    of ``radius`` from ``height`` below the base up to it (or holds the base inside)."""
    import coal

    from furniplan.geometry.coal_mesh import bvh, transform3s

    # The mesh in the base's frame, the pedestal below the base along its -z.
    T = np.asarray(np.linalg.solve(T_world_base, T_world_mesh), dtype=np.float64)
    h = max(height, 1e-3)
    below = np.eye(4)
    below[2, 3] = -0.5 * h  # the cylinder's centre, halfway down the pedestal
    result = coal.CollisionResult()
    args = (bvh(mesh), transform3s(T), coal.Cylinder(radius, h), transform3s(below))
    if coal.collide(*args, coal.CollisionRequest(), result):
        return True
    if not mesh.is_watertight:
        return False
    base = np.linalg.solve(T_world_mesh, T_world_base[:, 3])[:3]
    return bool(mesh.contains(base.reshape(1, 3))[0])
