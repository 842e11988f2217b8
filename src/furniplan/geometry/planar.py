"""Planar (2D) helpers: convex hulls, Minkowski differences, distances to convex
polygons and turns about z, on (n, 2) float arrays in metres."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull


def hull2d(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """(k, 2) convex hull of (n, 2) points, counter-clockwise."""
    return np.asarray(points[ConvexHull(points).vertices], dtype=float)


def minkowski_difference(
    obstacle: NDArray[np.float64], footprint: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(k, 2) the convex polygon {o − f}: translations ``t`` with ``footprint + t`` meeting
    ``obstacle`` are exactly the points of it."""
    pts = (obstacle[:, None, :] - footprint[None, :, :]).reshape(-1, 2)
    return hull2d(pts)


def distance_to_convex(p: NDArray[np.float64], poly: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n,) distance from (n, 2) points to the CCW convex (k, 2) polygon; 0 inside."""
    a, b = poly, np.roll(poly, -1, axis=0)
    d = b - a
    rel = p[:, None, :] - a[None]
    outside = (d[None, :, 0] * rel[..., 1] - d[None, :, 1] * rel[..., 0]) < 0.0
    t = np.clip((rel * d[None]).sum(axis=2) / np.maximum((d * d).sum(axis=1), 1e-300), 0, 1)
    dist = np.linalg.norm(rel - t[..., None] * d[None], axis=2).min(axis=1)
    return np.where(outside.any(axis=1), dist, 0.0)


def rot_z(yaw: float) -> NDArray[np.float64]:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def rot_z3(yaw: float) -> NDArray[np.float64]:
    R = np.eye(3)
    R[:2, :2] = rot_z(yaw)
    return R
