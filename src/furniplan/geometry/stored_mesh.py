"""``StoredMesh``: a mesh read back from furniplan's cache, as its arrays.

A command that only replays a plan (``furniplan validate``) reads a part's
vertices, faces, face normals and whether it is closed, all kept with it, and
so loads no mesh library. Anything else asked of it (rays, hulls, a copy) is
answered by the ``trimesh.Trimesh`` of the same arrays, made on first use: the
same mesh the loader made, since trimesh derives all it knows from the arrays.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    import trimesh


class StoredMesh:
    """A mesh's arrays, and its ``trimesh.Trimesh`` on first use (see the module).

    vertices: (n, 3) float, metres; faces: (m, 3) int; face_normals: (m, 3) float,
    unit; is_watertight: whether the mesh is closed. All read only.
    """

    def __init__(
        self,
        vertices: NDArray[np.float64],
        faces: NDArray[np.int64],
        face_normals: NDArray[np.float64],
        is_watertight: bool,
    ) -> None:
        self.vertices = _read_only(np.asarray(vertices, dtype=np.float64))
        self.faces = _read_only(np.asarray(faces, dtype=np.int64))
        self.face_normals = _read_only(np.asarray(face_normals, dtype=np.float64))
        self.is_watertight = bool(is_watertight)
        self._mesh: trimesh.Trimesh | None = None

    @property
    def triangles(self) -> NDArray[np.float64]:
        """(m, 3, 3) float, each face's corners."""
        return self.vertices[self.faces]

    @property
    def bounds(self) -> NDArray[np.float64]:
        """(2, 3) float, the axis-aligned bounds of the vertices."""
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    def trimesh(self) -> trimesh.Trimesh:
        """The ``trimesh.Trimesh`` of these arrays (made once)."""
        if self._mesh is None:
            import trimesh

            self._mesh = trimesh.Trimesh(
                vertices=self.vertices.copy(), faces=self.faces.copy(), process=False
            )
        return self._mesh

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__") or name == "_mesh":
            raise AttributeError(name)
        return getattr(self.trimesh(), name)

    def __reduce__(self) -> tuple[Any, ...]:
        return (StoredMesh, (self.vertices, self.faces, self.face_normals, self.is_watertight))


def _read_only(a: NDArray[Any]) -> NDArray[Any]:
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a
