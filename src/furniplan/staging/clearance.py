"""Which staging spots keep a turned footprint clear of the obstacles on the floor.

A footprint translated by ``t`` keeps a distance ``c`` from a convex obstacle exactly
when ``t`` keeps ``c`` from the Minkowski difference obstacle − footprint. Every point
o − f of that difference lies within the obstacle's and the footprint's radii (about
their vertices' mean) of the difference of their centres, so a spot farther from it
than both radii, the gap and a margin over rounding keeps the gap for sure: only the
spots nearer are measured against the difference, which is made only when one is.
The same spots are refused as when every spot is measured, and counted the same.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from furniplan.geometry.planar import minkowski_difference

# Beyond float rounding of the distances measured (metres): the bound is loose by far more.
RIM_MARGIN_M = 1e-9

Rim = tuple[NDArray[np.float64], float]
"""A polygon's (2,) centre (its vertices' mean) and its vertices' largest distance from it."""

Obstacle = tuple[str, NDArray[np.float64], float]
"""What blocks a spot (as the failure message names it), its polygon (k, 2), its gap (m)."""


def rim(poly: NDArray[np.float64]) -> Rim:
    """The ``Rim`` of the polygon (k, 2)."""
    centre = poly.mean(axis=0)
    return centre, float(np.sqrt(((poly - centre) ** 2).sum(axis=1).max()))


def maybe_within(t: NDArray[np.float64], obstacle: Rim, footprint: Rim, gap: float) -> NDArray:
    """(n,) bool: which footprints moved by ``t`` (n, 2) may come within ``gap`` of the
    obstacle (see the module)."""
    (c, r), (fc, fr) = obstacle, footprint
    reach = r + fr + gap + RIM_MARGIN_M
    return np.asarray(((t - (c - fc)) ** 2).sum(axis=1) < reach * reach)


def keep_clear(
    ok: NDArray[np.bool_],
    t: NDArray[np.float64],
    turned: tuple[int, NDArray[np.float64]],
    obstacles: list[Obstacle],
    rims: tuple[list[Rim], Rim],
    kept: tuple[dict[tuple[int, int], NDArray[np.float64]], dict[str, int]],
) -> None:
    """Clear ``ok`` (n,) where the footprint turned by yaw ``turned`` (its index and
    its polygon (j, 2)), moved by ``t`` (n, 2), comes within an obstacle's gap, the
    obstacles in turn. rims: the obstacles' and the turned footprint's; kept: the
    Minkowski differences by (yaw, obstacle), made when first needed, and the count
    of refusals by what refused them, added to."""
    from furniplan.staging.convex_distance import distance_to_convex

    k, fp = turned
    shapes, blocked = kept
    for m, (what, poly, gap) in enumerate(obstacles):
        live = np.flatnonzero(ok)
        if len(live) == 0:
            break
        live = live[maybe_within(t[live], rims[0][m], rims[1], gap)]
        if len(live) == 0:
            continue
        if (k, m) not in shapes:
            shapes[k, m] = minkowski_difference(poly, fp)
        free = distance_to_convex(np.ascontiguousarray(t[live]), shapes[k, m]) >= gap
        blocked[what] += int(np.count_nonzero(~free))
        ok[live[~free]] = False
