"""Candidate straight directions along which a part may leave.

Per part: the paper's Alg. 2 direction (and its z-mirror when it points down),
the world's ±x ±y ±z, the part's own axes (both signs) and its contact normals
(away from and towards each neighbour). Near-duplicates are dropped, the first
label kept.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

_SAME_COS = 1.0 - 1.0e-6
_WORLD = (("+z", (0, 0, 1)), ("+x", (1, 0, 0)), ("-x", (-1, 0, 0)), ("+y", (0, 1, 0)),
          ("-y", (0, -1, 0)), ("-z", (0, 0, -1)))  # fmt: skip


def dedupe(
    labelled: Iterable[tuple[str, NDArray[np.float64]]],
) -> list[tuple[str, NDArray[np.float64]]]:
    """Unit directions without near-duplicates (cosine above 1 - 1e-6), first label kept."""
    kept: list[tuple[str, NDArray[np.float64]]] = []
    for label, d in labelled:
        v = np.asarray(d, dtype=float)
        n = float(np.linalg.norm(v))
        if n < 1e-12:
            continue
        v = v / n
        if all(float(v @ k) < _SAME_COS for _, k in kept):
            kept.append((label, v))
    return kept


def candidate_directions(
    alg2_direction: NDArray[np.float64],
    part_axes: NDArray[np.float64],
    contact_normals: Iterable[tuple[str, NDArray[np.float64]]] = (),
) -> list[tuple[str, NDArray[np.float64]]]:
    """Labelled unit directions (3,) for one part.

    alg2_direction: (3,) the Alg. 2 direction (assembly centroid to part centroid).
    part_axes: (3, 3) the part's principal axes as rows, world frame.
    contact_normals: (neighbour name, (3,) normal from this part to the neighbour).
    """
    d = np.asarray(alg2_direction, dtype=float)
    out: list[tuple[str, NDArray[np.float64]]] = [("away from the assembly centroid", d)]
    if d[2] < 0.0:
        out.append(("away from the centroid, mirrored up", d * np.array([1.0, 1.0, -1.0])))
    out += [(label, np.array(v, dtype=float)) for label, v in _WORLD]
    for i, axis in enumerate(np.asarray(part_axes, dtype=float)):
        out += [(f"+part axis {i + 1}", axis), (f"-part axis {i + 1}", -axis)]
    for name, normal in contact_normals:
        n = np.asarray(normal, dtype=float)
        out += [(f"away from {name}", -n), (f"towards {name}", n)]
    return dedupe(out)


def in_plane(
    directions: Iterable[tuple[str, NDArray[np.float64]]],
    normal: NDArray[np.float64],
    min_sine: float = 0.7,
) -> list[tuple[str, NDArray[np.float64]]]:
    """The directions projected onto the plane normal to ``normal`` (3,), renormalised.

    Directions more than ~45° out of the plane (in-plane part below ``min_sine``)
    are dropped: they are not slides along the plane.
    """
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    out = []
    for label, d in directions:
        t = d - (d @ n) * n
        if float(np.linalg.norm(t)) >= min_sine:
            out.append((label, t))
    return dedupe(out)
