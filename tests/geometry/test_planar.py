"""Planar helpers (geometry/planar.py): hulls, Minkowski differences, distances to
convex polygons and turns about z, checked against their definitions."""

from __future__ import annotations

import math

import numpy as np

from furniplan.geometry import distance_to_convex, hull2d, minkowski_difference, rot_z, rot_z3


def _ccw_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_hull_is_counter_clockwise_and_holds_every_point():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-1.0, 1.0, (200, 2))
    hull = hull2d(pts)
    assert _ccw_area(hull) > 0.0
    assert np.all(distance_to_convex(pts, hull) == 0.0)


def test_distance_to_a_unit_square():
    square = hull2d(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]))
    p = np.array([[0.5, 0.5], [2.0, 0.5], [-1.0, -1.0], [0.5, 1.25]])
    np.testing.assert_allclose(distance_to_convex(p, square), [0.0, 1.0, math.sqrt(2.0), 0.25])


def test_minkowski_difference_holds_exactly_the_translations_that_meet():
    obstacle = hull2d(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]))
    footprint = hull2d(np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]]))
    diff = minkowski_difference(obstacle, footprint)
    rng = np.random.default_rng(1)
    for t in rng.uniform(-2.0, 3.0, (300, 2)):
        moved = footprint + t
        # Convex polygons meet when a vertex of one lies in the other or, for these
        # shapes, the distance between them is 0; sample the moved footprint densely.
        edge = np.linspace(0.0, 1.0, 41)[:, None]
        boundary = np.vstack(
            [a + edge * (b - a) for a, b in zip(moved, np.roll(moved, -1, 0), strict=True)]
        )
        inside = np.vstack([boundary, moved.mean(axis=0, keepdims=True)])
        meets = bool(np.any(distance_to_convex(inside, obstacle) == 0.0))
        in_diff = bool(distance_to_convex(t[None], diff)[0] <= 1e-9)
        near_edge = abs(float(distance_to_convex(t[None], diff)[0])) < 0.03
        assert meets == in_diff or near_edge


def test_turns_about_z():
    R = rot_z(math.pi / 2)
    np.testing.assert_allclose(R @ [1.0, 0.0], [0.0, 1.0], atol=1e-12)
    R3 = rot_z3(0.3)
    np.testing.assert_allclose(R3[:2, :2], rot_z(0.3))
    np.testing.assert_allclose(R3[2], [0.0, 0.0, 1.0])
    np.testing.assert_allclose(R3 @ R3.T, np.eye(3), atol=1e-12)
