"""A few axis-aligned boxes that together contain a mesh: its conservative cover.

The mesh is voxelised on a grid of ``pitch_m`` cells: every cell a triangle touches
(each triangle first cut until its edges are shorter than a cell, so its bounds span
at most two cells a side and mark no cell it misses by more than one), then every cell
the surface encloses. Cells are merged greedily into boxes, each grown along x, then
y, then z while every cell it takes is marked. Every point of a triangle lies in a cell
its bounds mark, every inner point in an enclosed cell: the boxes hold the whole mesh.
Where the boxes are more than ``max_boxes``, the grid is coarsened twice over and the
cover made again, so a round or slanted mesh is covered by few, larger boxes.
"""

from __future__ import annotations

import itertools

import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.ndimage import binary_fill_holes

COVER_PITCH_M = 0.03
"""The first grid's cell: a cover at most a cell (3 cm) beyond the mesh a side."""
MAX_COVER_BOXES = 24
"""At most this many boxes: each is one more shape in every arm's validity checks."""


def box_cover(
    mesh: trimesh.Trimesh, pitch_m: float = COVER_PITCH_M, max_boxes: int = MAX_COVER_BOXES
) -> NDArray[np.float64]:
    """(k, 2, 3) float, each box's lower and upper corner in the mesh's frame, metres;
    together they contain ``mesh``, k <= ``max_boxes``."""
    pitch = float(pitch_m)
    while True:
        boxes = _cover(mesh, pitch)
        if len(boxes) <= max_boxes:
            return boxes
        pitch *= 2.0


def _cover(mesh: trimesh.Trimesh, pitch: float) -> NDArray[np.float64]:
    lo, hi = np.asarray(mesh.bounds, dtype=float)
    shape = np.maximum(np.ceil((hi - lo) / pitch - 1e-9).astype(int), 1)
    vertices, faces = trimesh.remesh.subdivide_to_size(
        mesh.vertices, mesh.faces, max_edge=0.99 * pitch, max_iter=64
    )
    triangles = np.asarray(vertices, dtype=float)[np.asarray(faces)]
    first = _cell(triangles.min(axis=1), lo, pitch, shape)
    last = _cell(triangles.max(axis=1), lo, pitch, shape)
    marked = np.zeros(tuple(shape), dtype=bool)
    for step in itertools.product((0, 1), repeat=3):
        cells = np.minimum(first + np.array(step), last)
        marked[cells[:, 0], cells[:, 1], cells[:, 2]] = True
    marked = binary_fill_holes(marked)
    boxes = []
    for i0, i1 in _merged(marked):
        boxes.append([lo + i0 * pitch, np.minimum(lo + i1 * pitch, hi)])
    return np.array(boxes, dtype=float).reshape(-1, 2, 3)


def _cell(
    points: NDArray[np.float64], lo: NDArray[np.float64], pitch: float, shape: NDArray[np.int_]
) -> NDArray[np.int_]:
    """(n, 3) the grid cell of each point, clipped into the grid."""
    return np.clip(np.floor((points - lo) / pitch).astype(int), 0, shape - 1)


def _merged(marked: NDArray[np.bool_]) -> list[tuple[NDArray[np.int_], NDArray[np.int_]]]:
    """The marked cells as boxes (first cell, one past the last), greedily: each grown
    along x, then y, then z, while every cell it would take is marked and free."""
    free = marked.copy()
    out = []
    nx, ny, nz = free.shape
    for i, j, k in np.argwhere(marked):
        if not free[i, j, k]:
            continue
        i1 = i + 1
        while i1 < nx and free[i1, j, k]:
            i1 += 1
        j1 = j + 1
        while j1 < ny and free[i:i1, j1, k].all():
            j1 += 1
        k1 = k + 1
        while k1 < nz and free[i:i1, j:j1, k1].all():
            k1 += 1
        free[i:i1, j:j1, k:k1] = False
        out.append((np.array([i, j, k]), np.array([i1, j1, k1])))
    return out
