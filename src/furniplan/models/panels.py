"""Exact axis-aligned panels and the value every model builder returns.

Model meshes are in millimetres. Every coordinate is snapped to a grid of
2**-10 mm, which float32 (binary STL) and float64 both hold exactly up to
16 m, so faces meant to touch share identical coordinates in memory and in
the written files.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

GRID_MM = 2.0**-10

# Corner pattern and outward-wound faces of trimesh's unit box.
_UNIT = trimesh.creation.box()
_CORNER_IS_HIGH: NDArray[np.bool_] = _UNIT.vertices > 0.0
_FACES: NDArray[np.int64] = np.asarray(_UNIT.faces, dtype=np.int64)


def snap(values: ArrayLike) -> NDArray[np.float64]:
    """Round millimetre values to the shared grid (exact in float32)."""
    return np.round(np.asarray(values, dtype=np.float64) / GRID_MM) * GRID_MM


def panel(lo: Sequence[float], hi: Sequence[float]) -> trimesh.Trimesh:
    """A closed box spanning ``lo``..``hi`` (each (3,), mm), corners exactly at the bounds."""
    lo_s, hi_s = snap(lo), snap(hi)
    if np.any(hi_s <= lo_s):
        raise ValueError(f"empty panel bounds {lo_s} .. {hi_s}")
    vertices = np.where(_CORNER_IS_HIGH, hi_s, lo_s)
    return trimesh.Trimesh(vertices=vertices, faces=_FACES.copy(), process=False)


def cut(solid: trimesh.Trimesh, cutters: Iterable[trimesh.Trimesh]) -> trimesh.Trimesh:
    """``solid`` minus the union of ``cutters`` (manifold3d booleans), snapped to the grid."""
    result = trimesh.boolean.difference([solid, *cutters], engine="manifold")
    result = trimesh.Trimesh(vertices=snap(result.vertices), faces=result.faces, process=True)
    if not result.is_watertight or result.volume <= 0.0:
        raise RuntimeError("boolean cut produced an open or empty mesh")
    return result


def pair(a: str, b: str) -> tuple[str, str]:
    """A contact pair in a canonical (sorted) order."""
    return (a, b) if a < b else (b, a)


@dataclass(frozen=True, eq=False)
class ModelParts:
    """What a model builder makes.

    parts: part name -> closed mesh in mm at its assembled pose, z up, the
        assembly resting on z = 0; in construction order.
    contacts: the pairs of parts that touch face to face by construction,
        each pair sorted by name.
    """

    parts: dict[str, trimesh.Trimesh]
    contacts: frozenset[tuple[str, str]]
