"""Checks on raw meshes and part names before any geometry is computed."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import trimesh

from furniplan.errors import BlueprintError
from furniplan.geometry.coal_mesh import winding_numbers
from furniplan.geometry.part import Part

# Triangles lower than this fraction of the mesh size count as zero-area.
DEGENERATE_HEIGHT_FRACTION = 1.0e-9
# Even in millimetres this is 1000 km: such coordinates are corrupt data, not furniture.
MAX_COORDINATE = 1.0e9
# Two parts are the same part exported twice when bounds, volume and centroid agree to
# this fraction of the assembly size.
SAME_PART_FRACTION = 1.0e-6
# Triangles in a whole assembly that planning is known to fit in 4 GB of memory. Peak
# RSS grows by about 2.2 GB per million triangles (measured with `plan --no-arms`: a
# 1,000,000-triangle part peaked at 2.5 GB, a 2,000,000-triangle one at 4.7 GB).
MAX_TRIANGLES = 1_500_000
# Vertices of a part tested for lying inside another, and triangle-point pairs per batch.
_INSIDE_SAMPLES = 64
_WINDING_BATCH = 2_000_000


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
    try:
        clean.merge_vertices()
        size = float(np.ptp(clean.vertices, axis=0).max())
        keep = np.asarray(
            clean.nondegenerate_faces(height=DEGENERATE_HEIGHT_FRACTION * max(size, 1e-300)),
            dtype=bool,
        )
    except (ValueError, OverflowError, IndexError) as err:
        # What a damaged file's reader let through (triangles of the wrong shape,
        # numbers the vertex merge cannot hash) is no mesh to plan with.
        raise BlueprintError(
            f"{label}: the triangles cannot be read as a mesh ({err}); the file is probably "
            "damaged. Re-export the part."
        ) from err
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
    if clean.is_watertight and clean.is_winding_consistent and clean.volume < 0.0:
        warnings += (
            f"{label}: the triangles are wound inside out (normals point inward); "
            "turned outside out",
        )
    return clean, warnings


def check_overlapping_parts(parts: Sequence[Part]) -> None:
    """``BlueprintError`` when two parts are one part exported twice, or one part lies
    entirely inside another: no motion can put either there.

    parts: built parts at their final poses (world frame, metres).
    """
    if len(parts) < 2:
        return
    bounds = np.array([p.bounds for p in parts])
    size = float(np.ptp(bounds.reshape(-1, 3), axis=0).max())
    tol = SAME_PART_FRACTION * max(size, 1e-12)
    for i, a in enumerate(parts):
        for j in range(i + 1, len(parts)):
            b = parts[j]
            if (
                np.abs(bounds[i] - bounds[j]).max() <= tol
                and abs(a.volume_m3 - b.volume_m3) <= SAME_PART_FRACTION * max(a.volume_m3, 1e-300)
                and np.abs(a.centroid - b.centroid).max() <= tol
            ):
                raise BlueprintError(
                    f"parts {a.name!r} ({a.source}) and {b.name!r} ({b.source}) occupy the same "
                    "space (same bounds, volume and centroid): the part is exported twice. "
                    "Remove one of the files."
                )
    for i, inner in enumerate(parts):
        for j, outer in enumerate(parts):
            if i != j and _inside(inner, bounds[i], outer, bounds[j]):
                raise BlueprintError(
                    f"part {inner.name!r} ({inner.source}) lies entirely inside part "
                    f"{outer.name!r} ({outer.source}): no motion can put it there. If it is a "
                    f"dowel or insert, model the hole it sits in in {outer.name!r}; "
                    "otherwise remove the file."
                )


def _inside(inner: Part, inner_bounds, outer: Part, outer_bounds) -> bool:
    """Whether every sampled vertex of ``inner`` lies strictly inside closed ``outer``."""
    if not outer.watertight:
        return False
    if not (
        (inner_bounds[0] > outer_bounds[0]).all() and (inner_bounds[1] < outer_bounds[1]).all()
    ):
        return False
    vertices = np.asarray(inner.world_mesh.vertices, dtype=float)
    step = max(1, len(vertices) // _INSIDE_SAMPLES)
    points = vertices[::step]
    triangles = np.asarray(outer.world_mesh.triangles, dtype=float)
    batch = max(1, _WINDING_BATCH // len(triangles))
    for k in range(0, len(points), batch):
        if (winding_numbers(points[k : k + batch], triangles) < 0.5 + 1e-6).any():
            return False
    return True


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


def check_triangle_count(counts: Sequence[tuple[str, Path, int]], limit: int | None = None) -> None:
    """Refuse (``BlueprintError``) an assembly of more than ``limit`` (default
    ``MAX_TRIANGLES``) triangles, before the meshes cost memory: the message names the
    largest parts, their triangle counts, and how far to decimate.

    counts: (part name, file, triangles) for every part.
    """
    limit = MAX_TRIANGLES if limit is None else limit
    total = sum(n for _, _, n in counts)
    if total <= limit:
        return
    ranked = sorted(counts, key=lambda c: -c[2])
    name, source, n = ranked[0]
    others = "".join(f", {m!r} {k:,}" for m, _, k in ranked[1:3] if k)
    target = max(limit - (total - n), 12)
    raise BlueprintError(
        f"part {name!r} ({source}) has {n:,} triangles{others}: {total:,} in the assembly, "
        f"above the {limit:,} furniplan plans within 4 GB of memory (about 2.2 GB per "
        f"million triangles). Decimate {name!r} to at most {target:,} triangles: flat faces are "
        "what contacts and grasps use, so a panel needs 12. Use your CAD tool's export "
        "resolution, Blender's Decimate modifier, MeshLab's Quadric Edge Collapse "
        "Decimation, or trimesh's mesh.simplify_quadric_decimation(face_count=...)."
    )
