"""Bad blueprints give a ``BlueprintError`` that names the file and says what to do;
recoverable problems become warnings. Real files, written into tmp_path."""

from __future__ import annotations

import json
import os
import struct
import tempfile
from pathlib import Path

import numpy as np
import pytest
import trimesh
from conftest import box_mesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from furniplan.blueprint import load_assembly
from furniplan.errors import BlueprintError

BOX = ((0.4, 0.3, 0.02), (0.0, 0.0, 0.01))


def expect_error(path, *words, **options) -> str:
    """Load ``path``; it must raise BlueprintError whose message holds every word."""
    with pytest.raises(BlueprintError) as caught:
        load_assembly(path, **options)
    message = str(caught.value)
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"
    return message


def binary_stl(path: Path, triangles: np.ndarray, count: int | None = None) -> Path:
    """Write (n, 3, 3) triangles as binary STL; ``count`` overrides the header's count."""
    records = np.zeros(len(triangles), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    records["v"] = triangles
    header = b"\0" * 80 + struct.pack("<I", len(triangles) if count is None else count)
    path.write_bytes(header + records.tobytes())
    return path


def ascii_box(path: Path) -> list[str]:
    lines = trimesh.exchange.stl.export_stl_ascii(box_mesh(*BOX)).splitlines()
    path.write_text("\n".join(lines) + "\n")
    return lines


# ---------------------------------------------------------------- options and paths


def test_missing_path(tmp_path):
    expect_error(tmp_path / "nowhere", "nowhere", "no such file or folder", "STL")


def test_folder_without_meshes_says_what_it_holds(tmp_path):
    folder = tmp_path / "drawings"
    folder.mkdir()
    (folder / "notes.txt").write_text("hello")
    (folder / "sketch.dxf").write_text("0\nEOF\n")
    expect_error(folder, "drawings", "no mesh files", "notes.txt", "sketch.dxf", ".stl", ".obj")


def test_empty_folder(tmp_path):
    expect_error(tmp_path, "no mesh files", "nothing", ".stl")


def test_not_a_mesh_file(tmp_path):
    path = tmp_path / "table.txt"
    path.write_text("a table")
    expect_error(path, "table.txt", "not a mesh file", ".stl")


@pytest.mark.parametrize("units", ["inch", "MM", ""])
def test_bad_units_lists_options(tmp_path, units):
    expect_error(tmp_path, repr(units), "auto, mm, cm, m", units=units)


@pytest.mark.parametrize("up", ["w", "-z", "Z"])
def test_bad_up_lists_options(tmp_path, up):
    expect_error(tmp_path, repr(up), "z, y, x", up=up)


def test_duplicate_part_names(tmp_path):
    box_mesh(*BOX).export(tmp_path / "top.stl")
    box_mesh(*BOX).export(tmp_path / "top.obj")
    expect_error(tmp_path, "duplicate part name 'top'", "top.stl", "top.obj", "Rename")


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root reads anything")
def test_unreadable_file(tmp_path):
    path = tmp_path / "locked.stl"
    box_mesh(*BOX).export(path)
    path.chmod(0)
    try:
        expect_error(path, "locked.stl", "cannot read")
    finally:
        path.chmod(0o644)


# ---------------------------------------------------------------- broken STL


def test_truncated_binary_stl(tmp_path):
    path = tmp_path / "side.stl"
    box_mesh(*BOX).export(path)
    path.write_bytes(path.read_bytes()[:-20])
    expect_error(path, "side.stl", "truncated", "12 triangles", "Re-export")


def test_binary_stl_count_disagrees_with_size(tmp_path):
    path = binary_stl(tmp_path / "side.stl", box_mesh(*BOX).triangles, count=1000)
    expect_error(path, "side.stl", "1000 triangles", "684 bytes")


def test_stl_shorter_than_header(tmp_path):
    path = tmp_path / "stub.stl"
    path.write_bytes(b"\x01\x02\x03")
    expect_error(path, "stub.stl", "84-byte", "not an STL")


def test_ascii_stl_syntax_error_names_the_line(tmp_path):
    path = tmp_path / "leg.stl"
    lines = ascii_box(path)
    lines[4] = lines[4].replace("vertex", "vertx")
    path.write_text("\n".join(lines) + "\n")
    expect_error(path, "leg.stl", "syntax error on line 5", "expected 'vertex'", "vertx")


def test_ascii_stl_bad_number(tmp_path):
    path = tmp_path / "leg.stl"
    lines = ascii_box(path)
    lines[3] = "vertex 0.1 zero 0.3"
    path.write_text("\n".join(lines) + "\n")
    expect_error(path, "leg.stl", "line 4", "not a number")


def test_ascii_stl_truncated(tmp_path):
    path = tmp_path / "leg.stl"
    lines = ascii_box(path)
    path.write_text("\n".join(lines[:-3]) + "\n")
    expect_error(path, "leg.stl", "ends early", "truncated")


def test_empty_binary_stl(tmp_path):
    path = binary_stl(tmp_path / "nothing.stl", np.zeros((0, 3, 3)))
    expect_error(path, "nothing.stl", "no triangles")


def test_empty_ascii_stl(tmp_path):
    path = tmp_path / "nothing.stl"
    path.write_text("solid nothing\nendsolid nothing\n")
    expect_error(path, "nothing.stl", "no triangles")


def test_empty_obj(tmp_path):
    path = tmp_path / "nothing.obj"
    path.write_text("# exported by hand\n")
    expect_error(path, "nothing.obj", "no triangles")


def test_nan_coordinates_in_stl(tmp_path):
    triangles = box_mesh(*BOX).triangles.copy()
    triangles[3, 1, 2] = np.nan
    box_mesh(*BOX).export(tmp_path / "fine.stl")
    binary_stl(tmp_path / "broken.stl", triangles)
    expect_error(tmp_path, "'broken'", "broken.stl", "NaN or infinite")


def test_infinite_coordinates_in_obj(tmp_path):
    lines = str(box_mesh(*BOX).export(file_type="obj")).splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("v "))
    lines[first] = "v inf 0.0 0.0"
    path = tmp_path / "broken.obj"
    path.write_text("\n".join(lines) + "\n")
    expect_error(path, "broken.obj", "NaN or infinite")


def test_zero_volume_part(tmp_path):
    box_mesh(*BOX).export(tmp_path / "panel.stl")
    flat = np.array(
        [[[0, 0, 0], [0.3, 0, 0], [0.3, 0.3, 0]], [[0, 0, 0], [0.3, 0.3, 0], [0, 0.3, 0]]]
    )
    binary_stl(tmp_path / "sheet.stl", flat)
    expect_error(tmp_path, "'sheet'", "sheet.stl", "no volume", "closed solid")


def test_all_triangles_degenerate(tmp_path):
    line = np.array([[[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 0, 0], [0, 0, 0], [1, 1, 1]]])
    path = binary_stl(tmp_path / "line.stl", line)
    expect_error(path, "line.stl", "degenerate")


# ---------------------------------------------------------------- other formats


@pytest.mark.parametrize("ext", ["obj", "ply", "glb", "off"])
def test_garbage_file_names_the_file(tmp_path, ext):
    path = tmp_path / f"junk.{ext}"
    path.write_bytes(bytes(range(256)) * 4)
    expect_error(path, f"junk.{ext}")


def test_truncated_glb(tmp_path):
    path = tmp_path / "scene.glb"
    box_mesh(*BOX).export(path)
    path.write_bytes(path.read_bytes()[:100])
    expect_error(path, "scene.glb", "cannot read", "GLB")


def test_obj_face_with_missing_vertex(tmp_path):
    path = tmp_path / "holey.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n")
    expect_error(path, "holey.obj")


# ---------------------------------------------------------------- pose manifest


def manifest_folder(tmp_path: Path, config: object, raw: str | None = None) -> Path:
    folder = tmp_path / "asap"
    folder.mkdir()
    for name in ("0", "1"):
        trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(folder / f"{name}.obj")
    (folder / "config.json").write_text(raw if raw is not None else json.dumps(config))
    return folder


def test_manifest_not_json(tmp_path):
    folder = manifest_folder(tmp_path, None, raw='{"0": {"final_state": [0, 0, 0, 0, 0, 0]},,}')
    expect_error(folder, "config.json", "not valid JSON", "line 1")


def test_manifest_not_an_object(tmp_path):
    expect_error(manifest_folder(tmp_path, [1, 2, 3]), "config.json", "JSON object")


def test_manifest_without_final_state(tmp_path):
    folder = manifest_folder(tmp_path, {"0": {"initial_state": [0] * 6}})
    expect_error(folder, "config.json", "'0'", "final_state")


@pytest.mark.parametrize("state", [[0, 0, 0], [0, 0, 0, 0, 0, "x"], [0, 0, 0, 0, 0, None], 5])
def test_manifest_bad_final_state(tmp_path, state):
    folder = manifest_folder(tmp_path, {"0": {"final_state": state}})
    expect_error(folder, "config.json", "'0'", "six finite numbers")


def test_manifest_names_missing_mesh(tmp_path):
    config = {"0": {"final_state": [0] * 6}, "7": {"final_state": [0.2, 0, 0, 0, 0, 0]}}
    expect_error(manifest_folder(tmp_path, config), "config.json", "'7'", "7.obj", "0.obj")


# ---------------------------------------------------------------- warnings


def test_warnings_do_not_stop_loading(tmp_path):
    folder = tmp_path / "mm_parts"
    folder.mkdir()
    # Millimetres, guessed.
    box_mesh((400, 300, 20), (0, 0, 10)).export(folder / "panel.stl")
    # A lidless box: repaired.
    lidless = box_mesh((100, 100, 50), (0, 0, 45))
    lidless.update_faces(np.flatnonzero(lidless.face_normals[:, 2] < 0.5))
    lidless.export(folder / "tray.stl")
    # Open around a corner: convex hull.
    corner = box_mesh((50, 50, 50), (150, 0, 45))
    n = corner.face_normals
    corner.update_faces(np.flatnonzero((n[:, 2] > -0.5) & (n[:, 0] > -0.5)))
    corner.export(folder / "shell.stl")
    # One zero-area triangle among good ones.
    triangles = np.concatenate([box_mesh((50, 50, 50), (-150, 0, 45)).triangles, [[[0, 0, 0]] * 3]])
    binary_stl(folder / "cube.stl", triangles)

    assembly = load_assembly(folder)
    assert assembly.units == "mm"
    joined = "\n".join(assembly.warnings)
    assert "units: guessed 'mm' from the largest dimension 400 (use --units to override)" in joined
    tray = next(w for w in assembly.warnings if "'tray'" in w)
    assert "tray.stl" in tray and "not watertight" in tray and "repaired mesh" in tray
    shell = next(w for w in assembly.warnings if "'shell'" in w)
    assert "shell.stl" in shell and "not watertight" in shell and "convex hull" in shell
    cube = next(w for w in assembly.warnings if "'cube'" in w)
    assert "cube.stl" in cube and "removed 1 degenerate (zero-area) triangles" in cube
    assert len(assembly.warnings) == 4
    assert assembly.part("tray").volume_m3 == pytest.approx(0.1 * 0.1 * 0.05)
    assert assembly.part("cube").volume_m3 == pytest.approx(0.05**3)


# ---------------------------------------------------------------- fuzzing


def _load_or_blueprint_error(data: bytes, ext: str) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"fuzz.{ext}"
        path.write_bytes(data)
        for target in (path, Path(folder)):
            try:
                assembly = load_assembly(target)
            except BlueprintError as exc:
                assert "fuzz" in str(exc)
            else:
                assert all(p.volume_m3 > 0 for p in assembly.parts)


FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FUZZ
@given(data=st.binary(max_size=4096), ext=st.sampled_from(["stl", "obj", "ply", "off", "glb"]))
def test_fuzz_random_bytes(data, ext):
    _load_or_blueprint_error(data, ext)


@FUZZ
@given(data=st.binary(max_size=2048), ext=st.sampled_from(["stl", "obj"]))
def test_fuzz_text_like_bytes(data, ext):
    prefix = b"solid fuzz\nfacet normal 0 0 1\n" if ext == "stl" else b"v 0 0 0\nv 1 0 0\nf 1 2 "
    _load_or_blueprint_error(prefix + data, ext)


def _export(mesh: trimesh.Trimesh, file_type: str) -> bytes:
    data = mesh.export(file_type=file_type)
    return data.encode() if isinstance(data, str) else bytes(data)


_VALID = {
    "stl": _export(box_mesh(*BOX), "stl"),
    "ascii.stl": _export(box_mesh(*BOX), "stl_ascii"),
    "obj": _export(box_mesh(*BOX), "obj"),
    "ply": _export(box_mesh(*BOX), "ply"),
}


@FUZZ
@given(
    kind=st.sampled_from(sorted(_VALID)),
    cut=st.floats(0.0, 1.0),
    flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), max_size=4),
)
def test_fuzz_damaged_valid_files(kind, cut, flips):
    data = bytearray(_VALID[kind][: int(len(_VALID[kind]) * cut) or None])
    for where, value in flips:
        if data:
            data[int(where * (len(data) - 1))] = value
    _load_or_blueprint_error(bytes(data), kind.split(".")[-1])


@pytest.mark.parametrize("flips", [[(0.875, 11)], [(0.75, 10)]])
def test_damaged_obj_files_the_fuzzing_found_are_refused_naming_the_file(tmp_path, flips):
    """A vertical tab inside a number, a line break inside a vertex: trimesh reads
    triangles its vertex merge cannot hash, or of the wrong shape."""
    data = bytearray(_VALID["obj"][: int(len(_VALID["obj"]) * 0.875)])
    for where, value in flips:
        data[int(where * (len(data) - 1))] = value
    path = tmp_path / "shelf.obj"
    path.write_bytes(bytes(data))
    with pytest.raises(BlueprintError) as err:
        load_assembly(path)
    assert "shelf.obj" in str(err.value) and "damaged" in str(err.value)


def test_absurd_coordinates(tmp_path):
    triangles = box_mesh(*BOX).triangles * 1e30
    path = binary_stl(tmp_path / "huge.stl", triangles)
    expect_error(path, "huge.stl", "corrupt")
