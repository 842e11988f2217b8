"""The loaded assembly kept in the cache: read back as the loader made it, named by
every input it depends on, and a damaged or missing file only costs a load."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import TINY, write_stl_folder

from furniplan.blueprint import load_assembly, store_assembly, stored_assembly
from furniplan.geometry import Assembly, StoredMesh

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _same(a: Assembly, b: Assembly) -> None:
    assert (a.name, a.source, a.units, a.warnings, a.scale) == (
        b.name, b.source, b.units, b.warnings, b.scale)  # fmt: skip
    assert np.array_equal(a.T_world_cad, b.T_world_cad)
    for p, q in zip(a.parts, b.parts, strict=True):
        assert (p.name, p.source, p.volume_m3, p.thickness_m, p.watertight) == (
            q.name, q.source, q.volume_m3, q.thickness_m, q.watertight)  # fmt: skip
        assert (p.volume_method, p.holes) == (q.volume_method, q.holes)
        assert np.array_equal(p.T_world_part, q.T_world_part)
        assert np.array_equal(p.axes, q.axes)
        for x in ("vertices", "faces", "face_normals"):
            assert np.array_equal(getattr(p.mesh, x), getattr(q.mesh, x))
        assert p.mesh.is_watertight == q.mesh.is_watertight
        assert len(p.planar_faces) == len(q.planar_faces)
        for f, g in zip(p.planar_faces, q.planar_faces, strict=True):
            assert f.area_m2 == g.area_m2
            for x in ("normal", "centroid", "outline"):
                assert np.array_equal(getattr(f, x), getattr(g, x), equal_nan=True)


def test_the_assembly_reads_back_as_loaded(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("FURNIPLAN_CACHE_DIR", str(tmp_path / "cache"))
    source = EXAMPLES / "table"
    assert stored_assembly(source, "mm", "z", 1.0) is None
    loaded = load_assembly(source, units="mm")
    store_assembly(loaded, source, ("mm", "z", 1.0))
    back = stored_assembly(source, "mm", "z", 1.0)
    assert back is not None
    _same(loaded, back)
    mesh = back.parts[0].mesh
    assert isinstance(mesh, StoredMesh)
    # What the arrays do not hold comes from the mesh trimesh makes of them.
    assert mesh.volume == loaded.parts[0].mesh.volume
    # Another spelling of the same folder finds it, its paths written as given.
    other = tmp_path / "link"
    other.symlink_to(source)
    again = stored_assembly(other, "mm", "z", 1.0)
    assert again is not None and again.source == str(other)
    assert again.parts[0].source == str(other / Path(loaded.parts[0].source).name)


def test_any_other_input_is_another_entry(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("FURNIPLAN_CACHE_DIR", str(tmp_path / "cache"))
    folder = write_stl_folder(tmp_path / "tiny", TINY)
    loaded = load_assembly(folder, units="mm")
    store_assembly(loaded, folder, ("mm", "z", 1.0))
    assert stored_assembly(folder, "mm", "z", 1.0) is not None
    assert stored_assembly(folder, "cm", "z", 1.0) is None
    assert stored_assembly(folder, "mm", "y", 1.0) is None
    assert stored_assembly(folder, "mm", "z", 2.0) is None
    write_stl_folder(folder, {"block": ((100, 100, 60), (0, 0, 50))})  # a file changed
    assert stored_assembly(folder, "mm", "z", 1.0) is None


def test_a_damaged_entry_is_loaded_afresh(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("FURNIPLAN_CACHE_DIR", str(tmp_path / "cache"))
    folder = write_stl_folder(tmp_path / "tiny", TINY)
    store_assembly(load_assembly(folder, units="mm"), folder, ("mm", "z", 1.0))
    (entry,) = (tmp_path / "cache" / "assembly").glob("*.npz")
    entry.write_bytes(b"not a zip")
    assert stored_assembly(folder, "mm", "z", 1.0) is None
    blocked = tmp_path / "file"
    blocked.write_text("a file where the cache folder would go")
    monkeypatch.setenv("FURNIPLAN_CACHE_DIR", str(blocked))
    store_assembly(load_assembly(folder, units="mm"), folder, ("mm", "z", 1.0))  # no error
    assert stored_assembly(folder, "mm", "z", 1.0) is None


def test_the_cache_keeps_to_its_bound_dropping_what_was_used_longest_ago(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import os

    monkeypatch.setenv("FURNIPLAN_CACHE_DIR", str(tmp_path / "cache"))
    folder = tmp_path / "cache" / "assembly"
    entry, loaded = {}, {}
    for k, m in enumerate(("box", "table", "bookshelf")):
        loaded[m] = load_assembly(EXAMPLES / m, units="mm")
        before = set(folder.glob("*.npz"))
        store_assembly(loaded[m], EXAMPLES / m, ("mm", "z", 1.0))
        (entry[m],) = set(folder.glob("*.npz")) - before
        os.utime(entry[m], (1000.0 + k, 1000.0 + k))  # used in this order, long ago
    # Reading the box marks it as used: now the table was used longest ago.
    assert stored_assembly(EXAMPLES / "box", "mm", "z", 1.0) is not None
    size = {m: p.stat().st_size for m, p in entry.items()}
    # A bound that a fourth entry (the bookshelf at twice the size, about as large
    # as at once) takes the folder past, and that all but the table keep within.
    bound = (size["box"] + 2 * size["bookshelf"] + 3000) / 0.75
    assert sum(size.values()) + size["bookshelf"] > bound + 3000
    monkeypatch.setenv("FURNIPLAN_CACHE_MB", str(bound / 2**20))
    store_assembly(loaded["bookshelf"], EXAMPLES / "bookshelf", ("mm", "z", 2.0))
    assert not entry["table"].exists()
    for m in ("box", "bookshelf"):
        assert stored_assembly(EXAMPLES / m, "mm", "z", 1.0) is not None, m
