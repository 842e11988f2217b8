"""Planar regions in space: convex hulls of points in a plane, areas and centroids.

Arrays are world-frame metres: points (n, 3), a plane by a unit normal (3,) and a point
on it (3,).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import QhullError

from furniplan.geometry.planar import hull2d


def plane_axes(normal: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Two unit vectors (3,) that with ``normal`` make a right-handed orthonormal frame."""
    other = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = cross(normal, other)
    u /= np.linalg.norm(u)
    return u, cross(normal, u)


def cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """The cross products of (..., 3) vectors (``np.cross`` without its overhead, which
    outweighs the arithmetic on the few vectors of a patch)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def hull_in_plane(
    points: NDArray[np.float64], normal: NDArray[np.float64], origin: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(k, 3) the corners of the convex hull of ``points`` projected onto the plane.

    Counter-clockwise seen from the side ``normal`` points to. Points (nearly) on a line
    give that segment's two ends, points (nearly) at one place that place (k = 1): a
    line or a point contact.
    """
    u, v = plane_axes(normal)
    rel = np.asarray(points, dtype=float) - origin
    xy = np.column_stack([rel @ u, rel @ v])
    spread = float(np.ptp(xy, axis=0).max()) if len(xy) else 0.0
    try:
        # A hull far thinner than it is long is a line: qhull is unreliable there.
        corners = hull2d(xy)
        if _area2d(corners) <= 1e-6 * spread**2:
            raise QhullError("flat")
    except (QhullError, ValueError):
        corners = _segment(xy, spread)
    return origin + corners[:, :1] * u + corners[:, 1:] * v


def polygon_area_centroid(
    polygon: NDArray[np.float64], normal: NDArray[np.float64]
) -> tuple[float, NDArray[np.float64]]:
    """Area (m²) and area centroid (3,) of a planar polygon (k, 3), corners in order.

    A polygon without area (a point, a segment) has its corners' mean as centroid.
    """
    p = np.asarray(polygon, dtype=float)
    if len(p) < 3:
        return 0.0, p.mean(axis=0)
    twice = cross(p[1:-1] - p[0], p[2:] - p[0]) @ normal  # twice each fan triangle's area
    area = 0.5 * float(twice.sum())
    if abs(area) <= 0.0:
        return 0.0, p.mean(axis=0)
    centres = (p[0] + p[1:-1] + p[2:]) / 3.0
    return abs(area), (0.5 * twice) @ centres / area


def _area2d(poly: NDArray[np.float64]) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(x @ np.roll(y, -1) - y @ np.roll(x, -1)))


def _segment(xy: NDArray[np.float64], spread: float) -> NDArray[np.float64]:
    """The two extreme points of (n, 2) points along their main direction; one point when
    they all lie within a micrometre of each other."""
    if spread <= 1e-6:
        return xy.mean(axis=0, keepdims=True)
    centred = xy - xy.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    t = centred @ axis
    return xy[[int(np.argmin(t)), int(np.argmax(t))]]
