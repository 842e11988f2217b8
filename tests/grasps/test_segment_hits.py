"""The pads' segments meet a real part where trimesh's ray caster says they do:
the compiled nearest-hit test against the same triangles."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from furniplan.grasps import segment_first_hits

LEG = Path(__file__).resolve().parents[2] / "examples" / "table" / "leg_front_left.stl"


def _segments(mesh: trimesh.Trimesh, d: np.ndarray, n: int, seed: int) -> np.ndarray:
    """n origins around the mesh's box, 2 cm past its extent against ``d``."""
    rng = np.random.default_rng(seed)
    lo, hi = mesh.bounds
    pad = 0.25 * (hi - lo)
    origins = rng.uniform(lo - pad, hi + pad, size=(n, 3))
    return origins - d * float(np.max(hi - lo) + 0.02)


def test_nearest_hits_match_trimesh() -> None:
    mesh = trimesh.load_mesh(LEG)
    tris = np.ascontiguousarray(mesh.triangles)
    for seed, d in enumerate(np.eye(3).tolist() + [[0.6, 0.0, -0.8], [-0.36, 0.48, 0.8]]):
        d = np.asarray(d, dtype=float)
        origins = _segments(mesh, d, 300, seed)
        t_max = float(np.linalg.norm(mesh.bounds[1] - mesh.bounds[0])) + 0.05
        t, tri = segment_first_hits(tris, origins, d, t_max)
        where, ray, _ = mesh.ray.intersects_location(origins, np.tile(d, (len(origins), 1)))
        nearest = np.full(len(origins), np.inf)
        np.minimum.at(nearest, ray, np.einsum("ij,j->i", where - origins[ray], d))
        nearest[nearest > t_max] = np.inf
        hit = np.isfinite(nearest)
        assert 50 < hit.sum() < len(origins), "the segments should both meet and miss the leg"
        assert np.array_equal(np.isfinite(t), hit)
        np.testing.assert_allclose(t[hit], nearest[hit], atol=1e-9)
        # The triangle reported holds the hit.
        points = origins[hit] + t[hit, None] * d
        assert np.allclose(trimesh.triangles.closest_point(tris[tri[hit]], points), points)


def test_no_hit_beyond_the_segment() -> None:
    mesh = trimesh.load_mesh(LEG)
    tris = np.ascontiguousarray(mesh.triangles)
    d = np.array([0.0, 0.0, -1.0])
    origins = _segments(mesh, d, 200, 7)
    origins[:, 2] = mesh.bounds[1, 2] + 0.02  # 2 cm above the leg, a 1 cm segment down
    t, tri = segment_first_hits(tris, origins, d, 0.01)
    assert np.isfinite(segment_first_hits(tris, origins, d, 1.0)[0]).any()
    assert np.isinf(t).all() and (tri == 0).all()
