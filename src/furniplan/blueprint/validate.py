"""Checks on raw meshes and part names before any geometry is computed."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import trimesh

from furniplan.errors import BlueprintError

# Triangles lower than this fraction of the mesh size count as zero-area.
DEGENERATE_HEIGHT_FRACTION = 1.0e-9
# Even in millimetres this is 1000 km: such coordinates are corrupt data, not furniture.
MAX_COORDINATE = 1.0e9


def check_mesh(mesh: trimesh.Trimesh, label: str) -> tuple[trimesh.Trimesh, tuple[str, ...]]:
    """``mesh`` with merged vertices and zero-area triangles removed, plus warnings.

    ``label`` names the part and file in messages. Raises ``BlueprintError``
    for an empty mesh, non-finite coordinates, or only degenerate triangles.
    """
    if len(mesh.faces) == 0 or len(mesh.vertices) == 0:
        raise BlueprintError(
            f"{label}: the mesh is empty (no triangles). Export the part as a solid mesh."
        )
    bad = ~np.isfinite(mesh.vertices).all(axis=1)
    if bad.any():
        raise BlueprintError(
            f"{label}: {int(bad.sum())} of {len(mesh.vertices)} vertices have NaN or infinite "
            "coordinates. The export is broken; re-export the part."
        )
    largest = float(np.abs(mesh.vertices).max())
    if largest > MAX_COORDINATE:
        raise BlueprintError(
            f"{label}: a coordinate is {largest:.3g}, far beyond any furniture in mm, cm or m; "
            "the file is probably corrupt. Re-export the part."
        )
    clean = mesh.copy()
    clean.merge_vertices()
    size = float(np.ptp(clean.vertices, axis=0).max())
    keep = np.asarray(
        clean.nondegenerate_faces(height=DEGENERATE_HEIGHT_FRACTION * max(size, 1e-300)), dtype=bool
    )
    removed = int((~keep).sum())
    warnings: tuple[str, ...] = ()
    if removed == len(keep):
        raise BlueprintError(
            f"{label}: all {removed} triangles are degenerate (zero area); the mesh has no "
            "surface. Re-export the part."
        )
    if removed:
        clean.update_faces(keep)
        clean.remove_unreferenced_vertices()
        warnings = (f"{label}: removed {removed} degenerate (zero-area) triangles",)
    return clean, warnings


def check_unique_names(names: Sequence[str], sources: Sequence[Path]) -> None:
    """``BlueprintError`` naming the files when two parts would get the same name."""
    seen: dict[str, Path] = {}
    for name, source in zip(names, sources, strict=True):
        if name in seen:
            raise BlueprintError(
                f"duplicate part name {name!r}: both {seen[name]} and {source} give a part of "
                "that name. Rename or remove one of the files."
            )
        seen[name] = source
