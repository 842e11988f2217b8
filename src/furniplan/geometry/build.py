"""``build_part``: turn a mesh at its final pose into a frozen ``Part``.

Volume, centroid, thickness, principal axes and planar faces are computed once
here so every later stage reads them from the ``Part``.
"""

from __future__ import annotations

from dataclasses import replace

import networkx as nx
import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.config import Tolerances
from furniplan.errors import BlueprintError
from furniplan.geometry.open_mesh import Hole, close_small_holes, shell
from furniplan.geometry.part import Part, PlanarFace
from furniplan.geometry.poses import translation_pose

# A vertex of an outline is dropped when its two edges turn by less than this
# (sine of the angle): triangulations put extra vertices along straight edges.
_COLLINEAR_SINE = 1.0e-6


def build_part(name: str, source: str, world_mesh: trimesh.Trimesh, tolerances: Tolerances) -> Part:
    """Make the ``Part`` for ``world_mesh``, a surface in world coordinates (metres).

    The part frame has its origin at the volume centroid and the world's axes
    (as loaded; it stays fixed to the body when the assembly is turned).
    A mesh that is not watertight is repaired (vertices merged, winding made
    consistent, flat and small holes filled); if it stays open it becomes a shell
    (``open_mesh.py``), or its convex hull where that is its closure (a convex
    surface) or no shell can be made (not a manifold). ``volume_method`` says which,
    ``holes`` what was open. Inverted meshes are turned
    outside out. ``axes`` rows are ordered by decreasing oriented-bounding-box
    extent, so the last row is the thickness direction.

    Raises ``BlueprintError`` naming the part when the mesh is empty, holds
    non-finite coordinates or encloses (next to) no volume: thinner than
    ``tolerances.collision_m``.
    """
    label = f"part {name!r} ({source})"
    mesh = _clean_copy(world_mesh, label)
    try:
        # Mass properties of a zero-volume surface divide by zero; that case is reported below.
        with np.errstate(divide="ignore", invalid="ignore"):
            mesh, method, holes, surface = _closed_surface(mesh, tolerances)
            solid = mesh.convex_hull if method == "convex hull" else mesh
            volume = float(solid.volume)
            extents, axes = _oriented_axes(mesh)
    except Exception as exc:  # qhull and friends fail on flat or degenerate input
        # qhull's messages run to many lines of options; the first says what failed.
        first = str(exc).strip().splitlines()[0][:120] if str(exc).strip() else type(exc).__name__
        raise BlueprintError(
            f"{label}: the mesh encloses no volume ({len(mesh.faces)} triangles, "
            f"{len(mesh.vertices)} vertices; {first}). Export the part as a closed solid."
        ) from exc
    thickness = float(extents[-1])
    if not np.isfinite(volume) or thickness < tolerances.collision_m or volume <= 0.0:
        raise BlueprintError(
            f"{label}: the mesh encloses (next to) no volume "
            f"(volume {volume:.3g} m^3, thinnest extent {thickness:.3g} m). "
            "It is a flat sheet or degenerate surface; export the part as a closed solid."
        )
    if volume < tolerances.collision_m**3:
        raise BlueprintError(
            f"{label}: near-zero volume ({volume:.3g} m^3); "
            "check the units (--units) or export the part as a closed solid."
        )
    centroid = np.asarray(solid.center_mass, dtype=float)

    local = mesh.copy()
    local.apply_translation(-centroid)
    # Flat faces where the file has them: not on a hull's face across a hole.
    faces_of = local if surface is mesh else surface.copy().apply_translation(-centroid)
    return Part(
        name=name,
        source=source,
        mesh=local,
        T_world_part=translation_pose(centroid),
        volume_m3=volume,
        thickness_m=thickness,
        axes=axes,
        planar_faces=planar_faces(faces_of),
        watertight=bool(local.is_watertight and local.is_winding_consistent),
        volume_method=method,
        holes=tuple(holes),
    )


def _clean_copy(world_mesh: trimesh.Trimesh, label: str) -> trimesh.Trimesh:
    """A copy with merged vertices and without degenerate triangles."""
    if len(world_mesh.faces) == 0 or len(world_mesh.vertices) == 0:
        raise BlueprintError(f"{label}: the mesh holds no triangles; export the part as a solid.")
    if not np.isfinite(world_mesh.vertices).all():
        raise BlueprintError(
            f"{label}: the mesh has NaN or infinite vertex coordinates; re-export the part."
        )
    mesh = trimesh.Trimesh(
        vertices=np.asarray(world_mesh.vertices, dtype=float),
        faces=np.asarray(world_mesh.faces),
        process=False,
    )
    mesh.merge_vertices()
    scale = float(np.ptp(mesh.vertices, axis=0).max())
    mesh.update_faces(mesh.nondegenerate_faces(height=1.0e-9 * max(scale, 1.0e-12)))
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) == 0:
        raise BlueprintError(
            f"{label}: every triangle of the mesh is degenerate (zero area); re-export the part."
        )
    return mesh


def _closed_surface(
    mesh: trimesh.Trimesh, tolerances: Tolerances
) -> tuple[trimesh.Trimesh, str, list[Hole], trimesh.Trimesh]:
    """The mesh made closed and outward-facing if possible, how volume is to be found,
    the holes it had (``open_mesh.py``: small ones closed, else a hull or a shell), and
    the surface whose flat faces are the part's (the hull's cross holes)."""
    if mesh.is_watertight and mesh.is_winding_consistent:
        _outward(mesh)
        return mesh, "mesh", [], mesh
    repaired = mesh.copy()
    trimesh.repair.fix_winding(repaired)
    # A fan over a flat hole gives the exact volume and centroid; over a bent
    # hole it is a guess no better than the hull.
    if _holes_are_flat(repaired):
        filled = repaired.copy()
        trimesh.repair.fill_holes(filled)
        if filled.is_watertight and filled.is_winding_consistent:
            _outward(filled)
            return filled, "repaired mesh", [], filled
    closed, holes = close_small_holes(repaired, tolerances.open_hole_m)
    if closed.is_watertight and closed.is_winding_consistent:
        _outward(closed)
        return closed, "repaired mesh", holes, closed
    _outward_open(closed)
    still = [replace(h, closed="shell") if h.closed == "open" else h for h in holes]
    if _on_its_hull(closed):
        # A convex surface with holes (a box missing faces): its hull is its closure.
        hull = closed.convex_hull
        return hull, "convex hull", [replace(h, closed="hull") for h in still], closed
    solid = shell(closed, tolerances.open_shell_m)
    if solid is not None:
        return solid, "shell", still, solid
    # No shell of a surface that is not a manifold (an edge of three triangles): the
    # hull is then the one closed shape every check can use, larger than the part.
    left = [replace(h, closed="non-manifold") if h.closed == "shell" else h for h in still]
    return closed.convex_hull, "convex hull", left, closed


def _on_its_hull(mesh: trimesh.Trimesh) -> bool:
    """Whether every triangle of ``mesh`` lies on a face plane of its convex hull."""
    hull = mesh.convex_hull
    offsets = np.einsum("ij,ij->i", hull.face_normals, hull.triangles[:, 0])
    gaps = np.abs(mesh.triangles_center @ hull.face_normals.T - offsets[None, :]).min(axis=1)
    return bool(gaps.max() <= 1e-6 * float(np.ptp(mesh.vertices, axis=0).max()))


def _outward_open(mesh: trimesh.Trimesh) -> None:
    """Face an open mesh outward: its signed volume about the hull centroid must be positive."""
    tri = mesh.triangles - mesh.convex_hull.center_mass
    if np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() < 0.0:
        mesh.invert()


def _holes_are_flat(mesh: trimesh.Trimesh) -> bool:
    """Whether every boundary loop of ``mesh`` lies in a plane (to 1e-6 of the mesh size)."""
    boundary = trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)
    if len(boundary) == 0:
        return True
    tolerance = 1.0e-6 * float(np.ptp(mesh.vertices, axis=0).max())
    for loop in nx.cycle_basis(nx.from_edgelist(mesh.edges[boundary])):
        points = mesh.vertices[loop]
        centred = points - points.mean(axis=0)
        if np.linalg.svd(centred, compute_uv=False)[-1] > tolerance * np.sqrt(len(loop)):
            return False
    return True


def _outward(mesh: trimesh.Trimesh) -> None:
    """Turn inside-out bodies (negative enclosed volume) the right way, in place.

    A body nested inside another is left alone: it bounds a cavity, and its
    negative volume is right.
    """
    labels = trimesh.graph.connected_component_labels(mesh.face_adjacency, len(mesh.faces))
    tri = mesh.triangles
    signed = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
    volume = np.bincount(labels, weights=signed)
    if (volume >= 0.0).all():
        return
    low = np.full((len(volume), 3), np.inf)
    high = np.full((len(volume), 3), -np.inf)
    corners = tri.reshape(-1, 3)
    np.minimum.at(low, np.repeat(labels, 3), corners)
    np.maximum.at(high, np.repeat(labels, 3), corners)
    inside_out = []
    for body in np.flatnonzero(volume < 0.0):
        nested = (low <= low[body]).all(axis=1) & (high >= high[body]).all(axis=1)
        nested[body] = False
        if not nested.any():
            inside_out.append(body)
    if inside_out:
        flip = np.isin(labels, inside_out)
        faces = mesh.faces.copy()
        faces[flip] = faces[flip][:, ::-1]
        mesh.faces = faces


def _oriented_axes(mesh: trimesh.Trimesh) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Oriented-bounding-box extents, decreasing (3,), and the matching axes as rows (3, 3)."""
    to_box, extents = trimesh.bounds.oriented_bounds(mesh)
    order = np.argsort(-np.asarray(extents), kind="stable")
    axes = np.asarray(to_box, dtype=float)[:3, :3][order]
    if np.linalg.det(axes) < 0.0:
        axes[2] = -axes[2]
    return np.asarray(extents, dtype=float)[order], axes


def planar_faces(mesh: trimesh.Trimesh) -> tuple[PlanarFace, ...]:
    """The flat regions of ``mesh``: trimesh facets plus lone triangles, largest first.

    Coordinates are those of ``mesh``. Each outline is the region's outer
    boundary loop, counter-clockwise seen from outside, without collinear
    vertices.
    """
    n_faces = len(mesh.faces)
    group = np.full(n_faces, -1, dtype=np.int64)
    facets = mesh.facets
    if len(facets):
        members = np.concatenate(facets)
        group[members] = np.repeat(np.arange(len(facets)), [len(f) for f in facets])
    lone = np.flatnonzero(group < 0)
    group[lone] = len(facets) + np.arange(len(lone))
    n_groups = len(facets) + len(lone)

    area = mesh.area_faces
    group_area = np.bincount(group, weights=area, minlength=n_groups)
    weighted = mesh.triangles_center * area[:, None]
    centroid = (
        np.stack(
            [np.bincount(group, weights=weighted[:, k], minlength=n_groups) for k in range(3)],
            axis=1,
        )
        / group_area[:, None]
    )
    summed = mesh.face_normals * area[:, None]
    normal: NDArray[np.float64] = np.stack(
        [np.bincount(group, weights=summed[:, k], minlength=n_groups) for k in range(3)], axis=1
    ).astype(np.float64)
    # A fan closing a crack (a hole of no width) has no area: no face to grip.
    with np.errstate(divide="ignore", invalid="ignore"):
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    flat = group_area > 0.0

    outlines = _outer_loops(mesh, group, normal, n_groups)
    order = np.argsort(-group_area, kind="stable")
    return tuple(
        PlanarFace(
            normal=normal[g],
            area_m2=float(group_area[g]),
            centroid=centroid[g],
            outline=outlines[g],
        )
        for g in order
        if flat[g]
    )


def _outer_loops(
    mesh: trimesh.Trimesh,
    group: NDArray[np.int64],
    normal: NDArray[np.float64],
    n_groups: int,
) -> list[NDArray[np.float64]]:
    """Per face group, its largest boundary loop as (k, 3) points, CCW about ``normal``."""
    n_vertices = len(mesh.vertices)
    directed = mesh.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    edge_group = np.repeat(group, 3)
    # An edge is on a group's boundary when no other triangle of that group shares it.
    edge_key = directed.min(axis=1) * n_vertices + directed.max(axis=1)
    order = np.lexsort((edge_key, edge_group))
    same = (np.diff(edge_key[order]) == 0) & (np.diff(edge_group[order]) == 0)
    shared = np.zeros(len(order), dtype=bool)
    shared[1:] |= same
    shared[:-1] |= same
    boundary = np.empty(len(order), dtype=bool)
    boundary[order] = ~shared
    start, end, owner = directed[boundary, 0], directed[boundary, 1], edge_group[boundary]

    # Successor of a boundary edge: the edge of the same group leaving its end vertex.
    start_key = owner * n_vertices + start
    by_start = np.argsort(start_key, kind="stable")
    sorted_keys = start_key[by_start]
    wanted = owner * n_vertices + end
    pos = np.clip(np.searchsorted(sorted_keys, wanted), 0, max(len(sorted_keys) - 1, 0))
    found = sorted_keys[pos] == wanted if len(sorted_keys) else np.zeros(0, dtype=bool)
    successor = np.where(found, by_start[pos], -1)

    ordered, loop_offsets = _walk_loops(successor.tolist())
    lengths = np.diff(loop_offsets)
    loop_of = np.repeat(np.arange(len(lengths)), lengths)
    first = loop_offsets[:-1][loop_of]
    step = np.arange(len(ordered)) - first
    nxt = first + (step + 1) % lengths[loop_of]
    prv = first + (step - 1) % lengths[loop_of]
    points = mesh.vertices[start[ordered]]
    loop_group = owner[ordered[loop_offsets[:-1]]] if len(lengths) else np.zeros(0, np.int64)

    twice_area = np.einsum("ij,ij->i", np.cross(points, points[nxt]), normal[loop_group[loop_of]])
    signed = 0.5 * np.bincount(loop_of, weights=twice_area, minlength=len(lengths))
    # The outer loop of a group is its loop enclosing the largest area.
    candidates = np.flatnonzero(lengths >= 3)
    by_size = candidates[np.lexsort((-np.abs(signed[candidates]), loop_group[candidates]))]
    first_of_group = np.ones(len(by_size), dtype=bool)
    first_of_group[1:] = np.diff(loop_group[by_size]) != 0
    best_loop = np.full(n_groups, -1, dtype=np.int64)
    best_loop[loop_group[by_size[first_of_group]]] = by_size[first_of_group]

    before = points - points[prv]
    after = points[nxt] - points
    norms = np.linalg.norm(before, axis=1) * np.linalg.norm(after, axis=1)
    sine = np.linalg.norm(np.cross(before, after), axis=1) / np.maximum(norms, 1e-300)
    corner = (sine > _COLLINEAR_SINE) & (norms > 0.0)

    tri = mesh.triangles
    first_face = np.full(n_groups, -1, dtype=np.int64)
    first_face[group[::-1]] = np.arange(len(group))[::-1]
    outlines: list[NDArray[np.float64]] = []
    for g in range(n_groups):
        loop = best_loop[g]
        if loop < 0:  # no closed boundary found (broken topology): the first triangle
            outlines.append(np.array(tri[first_face[g]], dtype=float))
            continue
        run = slice(loop_offsets[loop], loop_offsets[loop + 1])
        keep = corner[run]
        outline = points[run][keep] if keep.sum() >= 3 else points[run]
        outlines.append(np.array(outline if signed[loop] > 0.0 else outline[::-1], dtype=float))
    return outlines


def _walk_loops(successor: list[int]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Follow successor links into loops.

    Returns the edge indices in loop order and (n_loops + 1,) offsets where each
    loop starts; an open chain (successor -1 or already used) ends its loop.
    """
    visited = [False] * len(successor)
    ordered: list[int] = []
    offsets = [0]
    for e0 in range(len(successor)):
        if visited[e0]:
            continue
        e = e0
        while e >= 0 and not visited[e]:
            visited[e] = True
            ordered.append(e)
            e = successor[e]
        offsets.append(len(ordered))
    return np.asarray(ordered, dtype=np.int64), np.asarray(offsets, dtype=np.int64)
