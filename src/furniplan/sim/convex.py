"""Convex pieces of a part mesh, for MuJoCo, which collides a mesh by its convex hull.

Polygonal furniture is bounded by planes, so a non-convex part (an L, a notched
panel) is cut exactly into convex pieces along the planes of the faces that
meet at its concave edges. Cuts are made with manifold3d; a part that is not a
closed manifold, or that needs too many pieces, falls back to its hull and
says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import manifold3d
import numpy as np
import trimesh

CONVEX_VOLUME_RATIO = 0.995  # a piece filling this share of its hull counts as convex
MAX_PIECES = 32
# Cutting exactly in the plane of a face leaves zero-thickness fins; a cut just
# beside it (either way, the better kept) leaves only a negligible sliver.
CUT_SHIFT_M = 1e-6


@dataclass(frozen=True, eq=False)
class ConvexPieces:
    """A part's collision geometry.

    pieces: convex meshes in the part frame, metres, together covering the part.
    exact: True when the pieces are the part itself (convex, or cut exactly);
        False when some piece is only a hull of a non-convex region.
    note: why the pieces are not exact, or "" when they are.
    """

    pieces: tuple[trimesh.Trimesh, ...]
    exact: bool
    note: str = ""


def _fill_ratio(mesh: trimesh.Trimesh) -> float:
    hull = mesh.convex_hull.volume
    return float(mesh.volume / hull) if hull > 0 else 1.0


def _to_manifold(mesh: trimesh.Trimesh) -> manifold3d.Manifold:
    m = manifold3d.Mesh(
        vert_properties=np.asarray(mesh.vertices, dtype=np.float32),
        tri_verts=np.asarray(mesh.faces, dtype=np.uint32),
    )
    return manifold3d.Manifold(m)


def _to_trimesh(man: manifold3d.Manifold) -> trimesh.Trimesh:
    out = man.to_mesh()
    mesh = trimesh.Trimesh(
        vertices=np.asarray(out.vert_properties, dtype=float)[:, :3],
        faces=np.asarray(out.tri_verts),
    )
    # cuts leave slivers and unused vertices on the plane that would swell hulls
    mesh.update_faces(mesh.nondegenerate_faces(height=1e-9))
    mesh.remove_unreferenced_vertices()
    return mesh


def _cut_planes(mesh: trimesh.Trimesh) -> list[tuple[np.ndarray, float]]:
    """Planes (normal, offset) of the faces adjacent to concave edges, deduplicated."""
    concave = ~mesh.face_adjacency_convex
    faces = np.unique(mesh.face_adjacency[concave].ravel())
    planes: list[tuple[np.ndarray, float]] = []
    for f in faces:
        n = mesh.face_normals[f]
        off = float(n @ mesh.triangles[f, 0])
        if not any(abs(n @ m - 1) < 1e-6 and abs(off - o) < 1e-7 for m, o in planes):
            planes.append((n, off))
    return planes


def _split(man: manifold3d.Manifold, depth: int, min_volume: float) -> list[manifold3d.Manifold]:
    mesh = _to_trimesh(man)
    if depth == 0 or _fill_ratio(mesh) >= CONVEX_VOLUME_RATIO:
        return [man]
    best: tuple[float, manifold3d.Manifold, manifold3d.Manifold] | None = None
    candidates = [
        (n, off + eps) for n, off in _cut_planes(mesh) for eps in (-CUT_SHIFT_M, CUT_SHIFT_M)
    ]
    for n, off in candidates:
        pos, neg = man.split_by_plane(tuple(float(x) for x in n), off)
        if pos.volume() < min_volume or neg.volume() < min_volume:
            continue  # the plane only grazes the piece
        # the cut that wastes least hull volume leaves the most convex halves
        waste = sum(_to_trimesh(h).convex_hull.volume - h.volume() for h in (pos, neg))
        if best is None or waste < best[0]:
            best = (waste, pos, neg)
    if best is None:
        return [man]
    return _split(best[1], depth - 1, min_volume) + _split(best[2], depth - 1, min_volume)


def convex_pieces(mesh: trimesh.Trimesh) -> ConvexPieces:
    """Split ``mesh`` into convex pieces (see module docstring)."""
    if not mesh.is_watertight:
        return ConvexPieces(
            (mesh.convex_hull,), False, "mesh is not closed: collides as its convex hull"
        )
    if _fill_ratio(mesh) >= CONVEX_VOLUME_RATIO:
        return ConvexPieces((mesh,), True)
    pieces: list[trimesh.Trimesh] = []
    exact = True
    for component in mesh.split(only_watertight=False):
        if _fill_ratio(component) >= CONVEX_VOLUME_RATIO:
            pieces.append(component)
            continue
        parts = _split(_to_manifold(component), 6, 1e-6 * component.volume)
        meshes = [_to_trimesh(p) for p in parts]
        exact = exact and all(_fill_ratio(m) >= CONVEX_VOLUME_RATIO for m in meshes)
        pieces.extend(meshes)
    if len(pieces) > MAX_PIECES:
        return ConvexPieces(
            (mesh.convex_hull,), False, f"needs {len(pieces)} convex pieces: uses its hull"
        )
    note = "" if exact else "some regions are not convex after cutting: their hulls collide"
    return ConvexPieces(tuple(pieces), exact, note)
