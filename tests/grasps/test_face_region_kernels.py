"""The face regions' compiled point tests against the numpy forms they replaced: on
the faces of real parts, the same true boundaries and the same clearances to the bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from furniplan.blueprint import load_assembly
from furniplan.grasps import face_region, region_clearance, region_grid

REPO = Path(__file__).resolve().parents[2]
BILLY = REPO.parent / "shared" / "data" / "ikea-dev" / "bookcase_billy_0190"


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _in_triangles(p, tri):
    if len(tri) == 0:
        return np.zeros(len(p), dtype=bool)
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    area = _cross(b - a, c - a)
    sign = np.where(area >= 0.0, 1.0, -1.0)
    eps = -1e-12 * np.abs(area)
    q = p[:, None, :]
    w0 = sign * _cross(b - a, q - a)
    w1 = sign * _cross(c - b, q - b)
    w2 = sign * _cross(a - c, q - c)
    return ((w0 >= eps) & (w1 >= eps) & (w2 >= eps)).any(axis=1)


def _nearest_segment(p, seg):
    a, d = seg[:, 0], seg[:, 1] - seg[:, 0]
    dd = np.maximum((d * d).sum(axis=1), 1e-300)
    rel = p[:, None, :] - a[None]
    t = np.clip((rel * d[None]).sum(axis=2) / dd, 0.0, 1.0)
    return np.linalg.norm(rel - t[..., None] * d[None], axis=2).min(axis=1, initial=np.inf)


def _true_boundary(tri2):
    """The boundary as ``face_regions`` found it with the numpy point test."""
    seg = np.stack([tri2, np.roll(tri2, -1, axis=1)], axis=2).reshape(-1, 2, 2)
    scale = max(float(np.ptp(tri2.reshape(-1, 2), axis=0).max()), 1e-9)
    q = np.round(seg / (1e-7 * scale)).astype(np.int64)
    swap = (q[:, 0, 0] > q[:, 1, 0]) | ((q[:, 0, 0] == q[:, 1, 0]) & (q[:, 0, 1] > q[:, 1, 1]))
    q[swap] = q[swap][:, ::-1]
    _, inverse, counts = np.unique(q.reshape(-1, 4), axis=0, return_inverse=True,
                                   return_counts=True)  # fmt: skip
    once = seg[counts[inverse.ravel()] == 1]
    if len(once) == 0:
        return once
    d = once[:, 1] - once[:, 0]
    length = np.linalg.norm(d, axis=1, keepdims=True)
    side = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.maximum(length, 1e-300)
    eps = 1e-6 * scale
    inner = np.ones(len(once), dtype=bool)
    for t in (0.25, 0.5, 0.75):
        mid = once[:, 0] + t * d
        inner &= _in_triangles(mid + eps * side, tri2) & _in_triangles(mid - eps * side, tri2)
    return once[~inner]


MODELS = {"bookshelf": (REPO / "examples" / "bookshelf", "mm"), "billy": (BILLY, "m")}


@pytest.mark.parametrize("name", sorted(MODELS))
def test_the_compiled_point_tests_keep_the_regions_and_clearances(name):
    folder, units = MODELS[name]
    if not folder.is_dir():
        pytest.skip(f"{folder} is absent")
    assembly = load_assembly(folder, units=units)
    rng = np.random.default_rng(0)
    filled = 0
    for part in assembly.parts:
        faces = part.planar_faces
        for index in sorted(range(len(faces)), key=lambda i: -faces[i].area_m2)[:2]:
            region = face_region(part, index, 0.0)
            if not len(region.triangles):
                continue
            filled += 1
            assert region.boundary.tobytes() == _true_boundary(region.triangles).tobytes()
            lo, hi = region.outline.min(axis=0), region.outline.max(axis=0)
            # Grid points, random ones and the triangles' corners and edge midpoints.
            corners = region.triangles.reshape(-1, 2)
            mids = 0.5 * (region.triangles + np.roll(region.triangles, -1, axis=1))
            extra = np.vstack([rng.uniform(lo - 0.01, hi + 0.01, size=(200, 2)), corners,
                               mids.reshape(-1, 2)])  # fmt: skip
            uv = region_grid(region, 0.01, extra)
            inside = _in_triangles(uv, region.triangles)
            from_numpy = np.where(inside & _in_polygon(uv, region.outline),
                                  _nearest_segment(uv, region.boundary), -1.0)  # fmt: skip
            assert region_clearance(region, uv).tobytes() == from_numpy.tobytes()
    assert filled > 3


def _in_polygon(p, poly):
    a, b = poly, np.roll(poly, -1, axis=0)
    px, py = p[:, None, 0], p[:, None, 1]
    crosses = (a[:, 1] > py) != (b[:, 1] > py)
    dy = np.where(b[:, 1] == a[:, 1], 1e-300, b[:, 1] - a[:, 1])
    x_at = a[:, 0] + (py - a[:, 1]) * (b[:, 0] - a[:, 0]) / dy
    return (crosses & (px < x_at)).sum(axis=1) % 2 == 1
