"""Loading blueprints (every input kind, unit and up axis) and building Parts."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh
from conftest import box_mesh
from scipy.spatial.transform import Rotation

from furniplan.blueprint import UP_ROTATIONS, load_assembly
from furniplan.config import Tolerances
from furniplan.errors import BlueprintError
from furniplan.geometry import build_part, planar_faces

DATA = Path(__file__).resolve().parents[3] / "shared" / "data"
IKEA = DATA / "ikea-dev"
IKEA_MODELS = sorted(p.name for p in IKEA.iterdir() if p.is_dir()) if IKEA.is_dir() else []

# A small table in metres, deliberately off-centre and off the floor in CAD
# coordinates, with a drawer box on +x so that mirror images are told apart.
OFFSET = np.array([1.5, -2.0, 0.3])
TABLE = {
    "top": ((0.8, 0.5, 0.02), (0.0, 0.0, 0.71)),
    "leg_a": ((0.04, 0.04, 0.7), (0.36, 0.21, 0.35)),
    "leg_b": ((0.04, 0.04, 0.7), (-0.36, 0.21, 0.35)),
    "leg_c": ((0.04, 0.04, 0.7), (-0.36, -0.21, 0.35)),
    "leg_d": ((0.04, 0.04, 0.7), (0.36, -0.21, 0.35)),
    "drawer": ((0.2, 0.3, 0.1), (0.25, 0.0, 0.65)),
}


def table_boxes(scale: float = 1.0) -> dict[str, tuple[tuple[float, ...], tuple[float, ...]]]:
    """TABLE shifted by OFFSET, in units where one metre is ``1 / scale``."""
    return {
        n: (tuple(np.asarray(e) / scale), tuple((np.asarray(c) + OFFSET) / scale))
        for n, (e, c) in TABLE.items()
    }


def assert_world_frame(assembly) -> None:
    low, high = assembly.bounds
    assert abs(low[0] + high[0]) < 1e-9 and abs(low[1] + high[1]) < 1e-9
    assert abs(low[2]) < 1e-9


def assert_table(assembly) -> None:
    """The table of TABLE, in metres, z up, in the world frame."""
    assert assembly.names == tuple(sorted(TABLE))
    assert_world_frame(assembly)
    for name, (extents, centre) in TABLE.items():
        part = assembly.part(name)
        # Binary STL stores float32: about 1e-7 relative.
        assert part.volume_m3 == pytest.approx(np.prod(extents), rel=1e-5)
        assert part.thickness_m == pytest.approx(min(extents), rel=1e-5)
        assert part.volume_method == "mesh" and part.watertight
        # TABLE spans x in [-0.4, 0.4], y in [-0.25, 0.25], z from 0: it is already centred.
        assert np.allclose(part.centroid, centre, atol=1e-6)


# ---------------------------------------------------------------- input kinds


@pytest.mark.parametrize("ascii", [False, True], ids=["binary", "ascii"])
def test_stl_folder(tmp_stl_folder, ascii):
    folder = tmp_stl_folder(table_boxes(), ascii=ascii)
    assembly = load_assembly(folder, units="m")
    assert_table(assembly)
    assert assembly.name == folder.name and assembly.units == "m"
    assert assembly.warnings == ()
    assert all(Path(p.source).parent == folder for p in assembly.parts)


def test_folder_of_mixed_formats(tmp_path):
    folder = tmp_path / "mixed"
    folder.mkdir()
    formats = ["stl", "obj", "ply", "off", "glb", "stl"]
    for (name, (extents, centre)), ext in zip(table_boxes().items(), formats, strict=True):
        box_mesh(extents, centre).export(folder / f"{name}.{ext.upper() if ext == 'off' else ext}")
    (folder / "notes.txt").write_text("not a mesh")
    assembly = load_assembly(folder, units="m")
    assert_table(assembly)
    assert {Path(p.source).suffix.lower() for p in assembly.parts} == {f".{e}" for e in formats}


def _scene_of_table() -> trimesh.Scene:
    """TABLE as a scene whose node transforms (not vertices) place the parts."""
    scene = trimesh.Scene()
    for name, (extents, centre) in table_boxes().items():
        pose = np.eye(4)
        pose[:3, :3] = Rotation.from_euler("z", 90, degrees=True).as_matrix()
        pose[:3, 3] = centre
        local = trimesh.creation.box(extents=extents)
        local.apply_transform(
            np.linalg.inv(pose) @ trimesh.transformations.translation_matrix(centre)
        )
        scene.add_geometry(local, node_name=name, geom_name=f"{name}_mesh", transform=pose)
    return scene


@pytest.mark.parametrize("ext", ["obj", "glb"])
def test_single_multibody_file(tmp_path, ext):
    path = tmp_path / f"table.{ext}"
    _scene_of_table().export(path)
    assembly = load_assembly(path, units="m")
    assert assembly.name == "table"
    # OBJ keeps object names (the geometry's), GLB keeps node names.
    expected = {n + ("_mesh" if ext == "obj" else "") for n in TABLE}
    assert set(assembly.names) == expected
    assert_world_frame(assembly)
    for name, (extents, centre) in TABLE.items():
        part = assembly.part(name + ("_mesh" if ext == "obj" else ""))
        assert part.volume_m3 == pytest.approx(np.prod(extents), rel=1e-6)
        assert np.allclose(part.centroid, centre, atol=1e-6)


@pytest.mark.parametrize("ext", ["stl", "ply"])
def test_single_file_split_into_connected_bodies(tmp_path, ext):
    meshes = [box_mesh(e, c) for e, c in table_boxes().values()]
    path = tmp_path / f"whole.{ext}"
    trimesh.util.concatenate(meshes).export(path)
    assembly = load_assembly(path, units="m")
    assert len(assembly.parts) == len(TABLE)
    assert all(n.startswith("whole_") for n in assembly.names)
    volumes = sorted(p.volume_m3 for p in assembly.parts)
    assert np.allclose(volumes, sorted(np.prod(e) for e, _ in TABLE.values()), rtol=1e-6)
    assert_world_frame(assembly)


def test_single_body_file_is_one_part(tmp_path):
    path = tmp_path / "panel.stl"
    box_mesh((0.6, 0.4, 0.018), (3.0, 3.0, 3.0)).export(path)
    assembly = load_assembly(path, units="m")
    assert assembly.names == ("panel",)
    assert np.allclose(assembly.parts[0].centroid, [0.0, 0.0, 0.009])


def test_ascii_stl_with_named_solids_gives_one_part_per_solid(tmp_path):
    text = ""
    for name, (extents, centre) in table_boxes().items():
        solid = trimesh.exchange.stl.export_stl_ascii(box_mesh(extents, centre))
        text += solid.replace("solid ", f"solid {name}", 1).replace("endsolid", f"endsolid {name}")
        text += "\n"
    path = tmp_path / "table.stl"
    path.write_text(text)
    assert_table(load_assembly(path, units="m"))


def _write_manifest_folder(folder: Path, poses: dict[str, list[float]], ext: str = "obj") -> None:
    folder.mkdir()
    for name, (extents, _) in TABLE.items():
        trimesh.creation.box(extents=extents).export(folder / f"{name}.{ext}")
    config = {n: {"initial_state": [0.0] * 6, "final_state": s} for n, s in poses.items()}
    (folder / "config.json").write_text(json.dumps(config, indent=2))


def test_manifest_folder_applies_final_state(tmp_path):
    rng = np.random.default_rng(7)
    poses = {
        name: [*((np.asarray(c) + OFFSET).tolist()), *rng.uniform(-np.pi, np.pi, 3).tolist()]
        for name, (_, c) in TABLE.items()
    }
    _write_manifest_folder(tmp_path / "asap", poses)
    assembly = load_assembly(tmp_path / "asap", units="m")
    # Reference: the same meshes moved by hand and loaded as a plain STL folder.
    plain = tmp_path / "plain"
    plain.mkdir()
    for name, (extents, _) in TABLE.items():
        state = np.asarray(poses[name])
        T = np.eye(4)
        T[:3, :3] = Rotation.from_euler("xyz", state[3:]).as_matrix()
        T[:3, 3] = state[:3]
        trimesh.creation.box(extents=extents).apply_transform(T).export(plain / f"{name}.stl")
    reference = load_assembly(plain, units="m")
    assert assembly.names == reference.names
    assert np.allclose(assembly.T_world_cad, reference.T_world_cad)
    for a, b in zip(assembly.parts, reference.parts, strict=True):
        assert np.allclose(a.centroid, b.centroid, atol=1e-6)  # STL is float32
        assert np.allclose(a.bounds, b.bounds, atol=1e-6)
        assert a.source.endswith(f"{a.name}.obj")
    assert_world_frame(assembly)


def test_manifest_warns_about_unlisted_meshes(tmp_path):
    poses = {n: [*c, 0.0, 0.0, 0.0] for n, (_, c) in TABLE.items() if n != "drawer"}
    _write_manifest_folder(tmp_path / "asap", poses)
    assembly = load_assembly(tmp_path / "asap", units="m")
    assert "drawer" not in assembly.names
    assert any("drawer.obj" in w and "config.json" in w for w in assembly.warnings)


def test_asap_beam(shared_data):
    folder = shared_data / "asap-beam"
    if not folder.is_dir():
        pytest.skip("asap-beam absent")
    assembly = load_assembly(folder, units="cm")
    assert assembly.names == ("0", "1", "2", "3", "6")
    assert np.allclose(np.diag(assembly.T_world_cad)[:3], 0.01)
    assert_world_frame(assembly)
    base = assembly.part("6")
    assert abs(base.bounds[0, 2]) < 1e-6  # the posts sink 3e-8 m further
    assert base.centroid[2] == min(p.centroid[2] for p in assembly.parts)
    for cap in ("0", "1"):
        for post in ("2", "3"):
            assert assembly.part(cap).centroid[2] > assembly.part(post).centroid[2]
            assert assembly.part(cap).bounds[1, 2] > assembly.part(post).bounds[1, 2]
    assert 0.05 < assembly.largest_dimension_m < 0.5
    assert all(p.volume_method == "mesh" for p in assembly.parts)


@pytest.mark.parametrize("model", IKEA_MODELS or ["<absent>"])
def test_ikea_models_load(model):
    if not IKEA_MODELS:
        pytest.skip("ikea-dev data absent")
    folder = IKEA / model
    assembly = load_assembly(folder)
    assert assembly.units == "m"
    assert any(w.startswith("units: guessed 'm'") for w in assembly.warnings)
    assert len(assembly.parts) == len(list(folder.glob("*.stl")))
    assert np.allclose(assembly.T_world_cad[:3, :3], np.eye(3))
    # The data is already in the world frame, so loading moves nothing (beyond rounding).
    assert np.abs(assembly.T_world_cad[:3, 3]).max() < 1e-3
    assert_world_frame(assembly)
    for part in assembly.parts:
        assert part.volume_m3 > 0.0 and part.thickness_m > 0.0
        assert sum(f.area_m2 for f in part.planar_faces) == pytest.approx(part.mesh.area)
        flagged = any(f"part {part.name!r}" in w and "watertight" in w for w in assembly.warnings)
        assert flagged == (part.volume_method != "mesh")


# ---------------------------------------------------------------- units, up, frame


@pytest.mark.parametrize("unit, scale", [("mm", 1e-3), ("cm", 1e-2), ("m", 1.0)])
def test_explicit_units(tmp_stl_folder, unit, scale):
    assembly = load_assembly(tmp_stl_folder(table_boxes(scale)), units=unit)
    assert_table(assembly)
    assert assembly.units == unit and assembly.warnings == ()
    assert np.allclose(assembly.T_world_cad[:3, :3], scale * np.eye(3))


@pytest.mark.parametrize("unit, scale", [("mm", 1e-3), ("cm", 1e-2), ("m", 1.0)])
def test_auto_units_guess_and_warn(tmp_stl_folder, unit, scale):
    assembly = load_assembly(tmp_stl_folder(table_boxes(scale)))
    assert assembly.units == unit
    assert_table(assembly)
    (warning,) = assembly.warnings
    largest = 0.8 / scale
    assert warning == (
        f"units: guessed '{unit}' from the largest dimension {largest:.4g} "
        "(use --units to override)"
    )


def test_implausible_explicit_units_warn(tmp_stl_folder):
    assembly = load_assembly(tmp_stl_folder(table_boxes(1e-3)), units="m")
    assert assembly.units == "m"
    assert any("800 m across" in w and "--units" in w for w in assembly.warnings)


@pytest.mark.parametrize("up", ["y", "x"])
def test_up_axis_turns_to_z(tmp_path, up):
    # Write the table with its height along ``up``: the inverse of the loader's rotation.
    to_file = UP_ROTATIONS[up].T
    boxes = {}
    folder = tmp_path / f"{up}_up"
    folder.mkdir()
    for name, (extents, centre) in table_boxes().items():
        mesh = box_mesh(extents, centre)
        mesh.vertices = mesh.vertices @ to_file.T
        mesh.export(folder / f"{name}.stl")
        boxes[name] = mesh
    assembly = load_assembly(folder, units="m", up=up)
    assert_table(assembly)
    R = assembly.T_world_cad[:3, :3]
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert np.allclose(R @ np.eye(3)["xyz".index(up)], [0.0, 0.0, 1.0])


def test_T_world_cad_maps_file_vertices_to_world(tmp_path):
    folder = tmp_path / "mm_y_up"
    folder.mkdir()
    file_vertices = {}
    for name, (extents, centre) in table_boxes(1e-3).items():
        mesh = box_mesh(extents, centre)
        mesh.vertices = mesh.vertices @ UP_ROTATIONS["y"]  # height along +y
        mesh.export(folder / f"{name}.stl")
        file_vertices[name] = np.array(mesh.vertices)
    assembly = load_assembly(folder, units="mm", up="y")
    assert_table(assembly)
    T = assembly.T_world_cad
    for name, cad in file_vertices.items():
        mapped = cad @ T[:3, :3].T + T[:3, 3]
        world = assembly.part(name).world_mesh.vertices
        gaps = np.linalg.norm(mapped[:, None, :] - world[None, :, :], axis=2).min(axis=1)
        assert gaps.max() < 1e-9


def test_loading_writes_nothing(tmp_stl_folder):
    folder = tmp_stl_folder(table_boxes())
    before = {p: p.stat().st_mtime_ns for p in folder.rglob("*")}
    load_assembly(folder)
    load_assembly(folder / "top.stl")
    assert {p: p.stat().st_mtime_ns for p in folder.rglob("*")} == before


def test_parts_sorted_by_name(tmp_stl_folder):
    boxes = {n: ((0.1, 0.1, 0.1), (i * 0.2, 0.0, 0.05)) for i, n in enumerate("zyxabc")}
    assert load_assembly(tmp_stl_folder(boxes), units="m").names == tuple("abcxyz")


# ---------------------------------------------------------------- Part construction


def test_build_part_frames_and_axes():
    rotation = Rotation.from_euler("z", 30, degrees=True).as_matrix()
    mesh = trimesh.creation.box(extents=(0.6, 0.3, 0.02))
    mesh.vertices = mesh.vertices @ rotation.T + [1.0, 2.0, 0.5]
    part = build_part("shelf", "shelf.stl", mesh, Tolerances())
    assert np.allclose(part.T_world_part[:3, :3], np.eye(3))
    assert np.allclose(part.centroid, [1.0, 2.0, 0.5])
    assert np.allclose(part.mesh.center_mass, 0.0, atol=1e-12)
    assert part.volume_m3 == pytest.approx(0.6 * 0.3 * 0.02)
    assert part.thickness_m == pytest.approx(0.02)
    assert np.allclose(np.abs(part.axes @ rotation), np.eye(3), atol=1e-9)
    assert np.linalg.det(part.axes) == pytest.approx(1.0)
    assert np.allclose(np.sort(part.world_mesh.vertices, axis=0), np.sort(mesh.vertices, axis=0))
    assert part.volume_method == "mesh" and part.watertight


def test_build_part_l_shape_centroid():
    a = box_mesh((0.4, 0.1, 0.1), (0.2, 0.05, 0.05))
    b = box_mesh((0.1, 0.3, 0.1), (0.05, 0.25, 0.05))
    mesh = trimesh.boolean.union([a, b], engine="manifold")
    part = build_part("l", "l.stl", mesh, Tolerances())
    va, vb = 0.4 * 0.1 * 0.1, 0.1 * 0.3 * 0.1
    expected = (va * np.array([0.2, 0.05, 0.05]) + vb * np.array([0.05, 0.25, 0.05])) / (va + vb)
    assert part.volume_m3 == pytest.approx(va + vb)
    assert np.allclose(part.centroid, expected)


def test_build_part_fixes_inverted_normals():
    mesh = box_mesh((0.3, 0.2, 0.1), (0.0, 0.0, 0.05))
    mesh.invert()
    assert mesh.volume < 0
    part = build_part("inside_out", "x.stl", mesh, Tolerances())
    assert part.volume_m3 == pytest.approx(0.006)
    assert part.volume_method == "mesh"
    for face in part.planar_faces:
        assert face.normal @ face.centroid > 0.0  # outward from the centroid


def test_build_part_repairs_a_hole():
    mesh = box_mesh((0.3, 0.2, 0.1), (0.0, 0.0, 0.05))
    top = np.flatnonzero(mesh.face_normals[:, 2] > 0.5)
    mesh.update_faces(np.setdiff1d(np.arange(len(mesh.faces)), top))
    assert not mesh.is_watertight
    part = build_part("lidless", "x.stl", mesh, Tolerances())
    assert part.volume_method == "repaired mesh" and part.watertight
    assert part.volume_m3 == pytest.approx(0.006)


def test_build_part_closes_an_open_convex_surface_by_its_hull():
    # A hole around a corner is not flat: filling it would cut the corner off.
    mesh = box_mesh((0.3, 0.2, 0.1), (0.0, 0.0, 0.05))
    normals = mesh.face_normals
    keep = np.flatnonzero((normals[:, 2] > -0.5) & (normals[:, 0] > -0.5))
    mesh.update_faces(keep)
    part = build_part("open_corner", "x.stl", mesh, Tolerances())
    # Its surface is convex: the hull closes it, and it collides as that (watertight).
    assert part.volume_method == "convex hull" and part.watertight
    assert [h.closed for h in part.holes] == ["hull"]
    assert len(part.planar_faces) == 4, "no face to grip where the file has none"
    assert part.volume_m3 == pytest.approx(0.006)
    assert np.allclose(part.centroid, [0.0, 0.0, 0.05])


def test_build_part_rejects_flat_sheet():
    sheet = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]])
    with pytest.raises(BlueprintError, match="'sheet'.*no volume"):
        build_part("sheet", "sheet.stl", sheet, Tolerances())


def test_build_part_does_not_modify_its_input():
    mesh = box_mesh((0.3, 0.2, 0.1), (1.0, 0.0, 0.05))
    mesh.invert()
    before = mesh.vertices.copy(), mesh.faces.copy()
    build_part("p", "p.stl", mesh, Tolerances())
    assert np.array_equal(mesh.vertices, before[0]) and np.array_equal(mesh.faces, before[1])


# ---------------------------------------------------------------- planar faces


def _signed_area(outline: np.ndarray, normal: np.ndarray) -> float:
    return 0.5 * float(np.cross(outline, np.roll(outline, -1, axis=0)).sum(axis=0) @ normal)


def test_planar_faces_of_a_box():
    extents = np.array([0.5, 0.3, 0.02])
    faces = planar_faces(trimesh.creation.box(extents=extents))
    assert len(faces) == 6
    areas = [f.area_m2 for f in faces]
    assert areas == sorted(areas, reverse=True)
    for face in faces:
        axis = int(np.argmax(np.abs(face.normal)))
        assert np.allclose(np.abs(face.normal), np.eye(3)[axis])
        assert face.area_m2 == pytest.approx(np.prod(np.delete(extents, axis)))
        assert np.allclose(face.centroid, face.normal * extents / 2.0)
        assert face.outline.shape == (4, 3)
        assert np.allclose(face.outline[:, axis], face.centroid[axis])
        assert _signed_area(face.outline, face.normal) == pytest.approx(face.area_m2)


def test_planar_face_outline_is_the_outer_boundary():
    plate = trimesh.boolean.difference(
        [box_mesh((0.6, 0.4, 0.02), (0.0, 0.0, 0.0)), box_mesh((0.1, 0.1, 0.1), (0.1, 0.05, 0.0))],
        engine="manifold",
    )
    top = next(f for f in planar_faces(plate) if f.normal[2] > 0.5)
    assert top.area_m2 == pytest.approx(0.6 * 0.4 - 0.1 * 0.1)
    assert len(top.outline) == 4  # the rectangle's corners; points along its edges dropped
    assert np.allclose(np.ptp(top.outline, axis=0), [0.6, 0.4, 0.0])
    assert _signed_area(top.outline, top.normal) == pytest.approx(0.6 * 0.4)


def test_planar_faces_include_lone_triangles():
    sphere = trimesh.creation.icosphere(subdivisions=1)
    faces = planar_faces(sphere)
    assert len(faces) == len(sphere.faces) == 80
    assert sum(f.area_m2 for f in faces) == pytest.approx(sphere.area)
    assert all(f.outline.shape == (3, 3) for f in faces)


def test_planar_faces_of_a_cylinder():
    cylinder = trimesh.creation.cylinder(radius=0.1, height=0.5, sections=16)
    faces = planar_faces(cylinder)
    assert len(faces) == 2 + 16  # two caps, sixteen flat side strips
    caps = [f for f in faces if abs(f.normal[2]) > 0.99]
    assert len(caps) == 2 and all(len(f.outline) == 16 for f in caps)
    assert sum(f.area_m2 for f in faces) == pytest.approx(cylinder.area)


def test_build_part_flips_only_the_inverted_body():
    a = box_mesh((0.1, 0.1, 0.1), (0.0, 0.0, 0.05))
    b = box_mesh((0.1, 0.1, 0.1), (0.3, 0.0, 0.05))
    b.invert()
    pair = trimesh.util.concatenate([a, b])
    assert isinstance(pair, trimesh.Trimesh)
    part = build_part("pair", "x.stl", pair, Tolerances())
    assert part.volume_m3 == pytest.approx(2e-3)
    assert np.allclose(part.centroid, [0.15, 0.0, 0.05])


def test_build_part_keeps_a_cavity():
    outer = box_mesh((0.2, 0.2, 0.2), (0.0, 0.0, 0.1))
    cavity = box_mesh((0.1, 0.1, 0.1), (0.0, 0.0, 0.1))
    cavity.invert()
    hollow = trimesh.util.concatenate([outer, cavity])
    assert isinstance(hollow, trimesh.Trimesh)
    part = build_part("hollow", "x.stl", hollow, Tolerances())
    assert part.volume_m3 == pytest.approx(0.008 - 0.001)


def test_open_inverted_mesh_faces_outward():
    mesh = box_mesh((0.3, 0.2, 0.1), (0.0, 0.0, 0.05))
    n = mesh.face_normals
    mesh.update_faces(np.flatnonzero((n[:, 2] > -0.5) & (n[:, 0] > -0.5)))
    mesh.invert()
    part = build_part("open_inverted", "x.stl", mesh, Tolerances())
    assert part.volume_method == "convex hull"
    for face in part.planar_faces:
        assert face.normal @ face.centroid > 0.0
