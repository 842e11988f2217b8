"""What an open mesh collides as: one policy, decided when the part is loaded.

A part whose mesh stays open after the loader's repairs has holes: boundary
loops of edges used by one triangle. Its hull stands far from it where the
holes are large (an open-bottomed seat's hull fills the space under it), so it
stands in for the part only where it is the surface's own closure or nothing
else closes it:

- a hole at most ``Tolerances.open_hole_m`` across is closed by a fan of
  triangles from its centroid (material added only within the hole);
- a convex surface still open (a box missing faces) is closed by its hull,
  which then stands nowhere away from it (``build.py``);
- any other part still open collides as a shell: its surface, kept where it
  is, and the same surface moved ``Tolerances.open_shell_m`` inwards, joined
  along the holes' edges. The real part has material behind its visible
  surface; the shell states how much is assumed;
- a surface no shell can be made of (not a manifold: an edge shared by three
  triangles) is closed by its hull, larger than the part, and the loader says so.

The result is one closed surface, the part's ``mesh``, which every check uses:
the planner's (coal, winding numbers) and the simulator's (convex pieces and
their confirmation on the real mesh) alike.
"""

from __future__ import annotations

import networkx as nx
import numpy as np
import trimesh
from numpy.typing import NDArray

from furniplan.geometry.holes import Hole

__all__ = ["Hole", "boundary_loops", "close_small_holes", "shell"]


def boundary_loops(mesh: trimesh.Trimesh) -> list[list[int]]:
    """The mesh's boundary loops as vertex index cycles (edges used by one triangle)."""
    boundary = trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)
    if len(boundary) == 0:
        return []
    graph = nx.from_edgelist(mesh.edges[boundary])
    return [list(c) for c in nx.cycle_basis(graph)]


def _span(points: NDArray[np.float64]) -> float:
    return float(np.ptp(points, axis=0).max()) if len(points) else 0.0


def close_small_holes(
    mesh: trimesh.Trimesh, max_span_m: float
) -> tuple[trimesh.Trimesh, list[Hole]]:
    """``mesh`` with every hole at most ``max_span_m`` across closed by a fan from its
    centroid, and every hole found (closed by "fan", or left "open")."""
    loops = boundary_loops(mesh)
    vertices = [np.asarray(mesh.vertices, dtype=float)]
    faces = [np.asarray(mesh.faces)]
    holes: list[Hole] = []
    n = len(mesh.vertices)
    for loop in loops:
        points = mesh.vertices[loop]
        centre = points.mean(axis=0)
        small = _span(points) <= max_span_m
        at = (float(centre[0]), float(centre[1]), float(centre[2]))
        holes.append(Hole(len(loop), at, _span(points),
                          "fan" if small else "open"))  # fmt: skip
        if not small:
            continue
        vertices.append(centre[None])
        ring = np.asarray(loop)
        faces.append(_fan(mesh, ring, n))
        n += 1
    if not any(h.closed == "fan" for h in holes):
        return mesh, holes
    closed = trimesh.Trimesh(np.vstack(vertices), np.vstack(faces), process=False)
    trimesh.repair.fix_winding(closed)
    return closed, holes


def _fan(mesh: trimesh.Trimesh, ring: NDArray[np.int64], centre: int) -> NDArray[np.int64]:
    """Triangles from vertex ``centre`` to each edge of the loop ``ring``, wound against
    the open triangle at each edge (so the surface stays consistently wound)."""
    out = []
    edge_dirs = {(int(a), int(b)) for a, b in mesh.edges}  # directed edges of the triangles
    for a, b in zip(ring, np.roll(ring, -1), strict=True):
        a, b = int(a), int(b)
        # A triangle uses (a, b) in its order: the fan's triangle takes it reversed.
        out.append((b, a, centre) if (a, b) in edge_dirs else (a, b, centre))
    return np.asarray(out, dtype=np.int64)


def shell(mesh: trimesh.Trimesh, thickness_m: float) -> trimesh.Trimesh | None:
    """The open ``mesh`` (wound outward) as a closed shell: its surface, the surface
    moved ``thickness_m`` inwards along the vertex normals, and a strip joining them
    along each hole's edges. None when that is not closed (a mesh that is not a
    manifold surface)."""
    v = np.asarray(mesh.vertices, dtype=float)
    f = np.asarray(mesh.faces)
    n = len(v)
    inner = v - thickness_m * np.asarray(mesh.vertex_normals, dtype=float)
    faces = [f, f[:, ::-1] + n]
    boundary = trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)
    edges = mesh.edges[boundary]  # directed as their triangle runs them
    if len(edges):
        a, b = edges[:, 0], edges[:, 1]
        faces += [np.column_stack([b, a, a + n]), np.column_stack([b, a + n, b + n])]
    out = trimesh.Trimesh(np.vstack([v, inner]), np.vstack(faces), process=False)
    if not (out.is_watertight and out.is_winding_consistent):
        return None
    return out
