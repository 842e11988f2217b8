"""Which files are mesh files: their extensions, read without any mesh library."""

from __future__ import annotations

from pathlib import Path

MESH_EXTENSIONS = (".stl", ".obj", ".ply", ".glb", ".gltf", ".3mf", ".off")


def is_mesh_file(path: Path) -> bool:
    """Whether ``path`` is a visible file with one of ``MESH_EXTENSIONS``."""
    return (
        path.is_file() and not path.name.startswith(".") and path.suffix.lower() in MESH_EXTENSIONS
    )
