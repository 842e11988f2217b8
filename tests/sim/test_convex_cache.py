"""CoACD's pieces, and the cut convex pieces, are kept on disk by the mesh's content:
read back the same, never for another mesh, and a cache that is damaged or cannot be
written changes nothing but the time taken."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from furniplan.geometry import StoredMesh
from furniplan.sim import approximate_pieces, convex, convex_pieces


def _ring() -> trimesh.Trimesh:
    """A coarse ring: no face planes cut it into convex pieces, so CoACD is what fits it."""
    return trimesh.creation.torus(major_radius=0.1, minor_radius=0.01, major_sections=10,
                                  minor_sections=5)  # fmt: skip


def _same(a: convex.ConvexPieces, b: convex.ConvexPieces) -> bool:
    return len(a.pieces) == len(b.pieces) and all(
        np.array_equal(p.vertices, q.vertices) and np.array_equal(p.faces, q.faces)
        for p, q in zip(a.pieces, b.pieces, strict=True)
    )


def _no_coacd(*args: object, **kwargs: object) -> None:
    raise AssertionError("CoACD ran: the cache was not read")


def test_pieces_are_read_back_the_same_and_only_for_the_same_mesh(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("FURNIPLAN_CACHE_DIR", str(tmp_path))
    ring = _ring()
    first = approximate_pieces(ring)
    assert len(first.pieces) > 1 and not first.exact
    assert len(list((tmp_path / "coacd").glob("*.npz"))) == 1
    assert not list((tmp_path / "coacd").glob(".*.part")), "no temporary file left behind"

    with monkeypatch.context() as m:
        m.setattr("coacd.run_coacd", _no_coacd)  # imported where it runs
        assert _same(approximate_pieces(ring.copy()), first)  # by content, not identity
        moved = ring.copy()
        moved.vertices[0] += 1e-4  # another mesh: its own pieces
        with pytest.raises(AssertionError, match="CoACD ran"):
            approximate_pieces(moved)

    # A damaged file is computed again and replaced.
    (stored,) = (tmp_path / "coacd").glob("*.npz")
    stored.write_bytes(b"not a zip")
    assert _same(approximate_pieces(ring), first)
    with monkeypatch.context() as m:
        m.setattr("coacd.run_coacd", _no_coacd)  # imported where it runs
        assert _same(approximate_pieces(ring), first)


def test_a_cache_that_cannot_be_written_is_only_not_kept(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    blocked = tmp_path / "file"
    blocked.write_text("a file where the cache folder would go")
    monkeypatch.setenv("FURNIPLAN_CACHE_DIR", str(blocked))
    assert len(approximate_pieces(_ring()).pieces) > 1


def test_the_cache_folder_follows_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("FURNIPLAN_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", "/somewhere")
    assert convex.cache_dir() == Path("/somewhere/furniplan")
    monkeypatch.setenv("FURNIPLAN_CACHE_DIR", "/mine")
    assert convex.cache_dir() == Path("/mine")


def _notched() -> trimesh.Trimesh:
    """An L of two boxes: cut into two convex pieces."""
    a = trimesh.creation.box(extents=(0.4, 0.1, 0.02)).apply_translation((0.2, 0.05, 0.01))
    b = trimesh.creation.box(extents=(0.1, 0.3, 0.02)).apply_translation((0.05, 0.15, 0.01))
    out = a.union(b)
    assert out.is_watertight
    return out


def test_cut_pieces_are_read_back_the_same(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("FURNIPLAN_CACHE_DIR", str(tmp_path))
    shape = _notched()
    first = convex_pieces(shape)
    assert len(first.pieces) == 2 and first.exact
    back = convex_pieces(shape.copy())
    assert all(isinstance(p, StoredMesh) for p in back.pieces)
    assert _same(back, first) and (back.exact, back.note) == (first.exact, first.note)
    for p, q in zip(back.pieces, first.pieces, strict=True):
        assert np.array_equal(p.face_normals, q.face_normals)
        assert p.is_watertight == q.is_watertight
    # Another setting is another entry; a hull's note is kept with it.
    hull = convex_pieces(shape, 0.5)
    assert len(hull.pieces) == 1 and not hull.exact
    assert convex_pieces(shape, 0.5).note == hull.note
    assert len(list((tmp_path / "convex").glob("*.npz"))) == 2
