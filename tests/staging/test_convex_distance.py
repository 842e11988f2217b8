"""Staging's compiled distance to a convex polygon against the numpy form it replaced:
the same distances to the bit, inside, on the edges and corners, and outside."""

from __future__ import annotations

import numpy as np

from furniplan import geometry, staging


def test_the_compiled_distance_keeps_the_numpy_distances():
    rng = np.random.default_rng(7)
    for _ in range(300):
        a = rng.normal(scale=rng.choice([0.01, 0.3, 2.0]), size=(rng.integers(3, 12), 2))
        b = rng.normal(scale=0.2, size=(rng.integers(1, 6), 2))
        poly = geometry.minkowski_difference(a, b)  # CCW, as staging makes them
        corners = np.vstack([poly, 0.5 * (poly + np.roll(poly, -1, axis=0))])
        p = np.vstack([rng.normal(scale=1.0, size=(50, 2)), corners, poly.mean(axis=0)[None]])
        got = staging.distance_to_convex(p, poly)
        assert got.tobytes() == geometry.distance_to_convex(p, poly).tobytes()
        assert (got == 0.0).any() and (got > 0.0).any()
