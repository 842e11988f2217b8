"""Obstacles given as meshes in a cell file: an L-shaped fence (millimetres) and a round
column (metres), STL files beside the cell file. Their covers hold them; the cell reads
back from a plan's record without the files; malformed meshes are refused naming the
field and the file; a plan in the cell passes the checker and MuJoCo; the checker
judges by the mesh, not its cover, and catches an arm moved into it; exports carry it;
``cell check`` draws it."""

from __future__ import annotations

import copy
import json
import struct
from pathlib import Path

import coal
import jsonschema
import mujoco
import numpy as np
import pytest
import trimesh
import yaml
from conftest import run_command

from furniplan.cell import CellFileError, cell_from_dict, cell_schema, cell_to_dict, load_cell
from furniplan.check import cell_obstacles, check_two_arm_plan
from furniplan.geometry import MAX_COVER_BOXES, box_cover, transform3s
from furniplan.io import export_plan, plan_from_dict, plan_to_dict, read_plan, write_plan
from furniplan.pipeline import Site, plan_path
from furniplan.sim import validate_plan

ROOT = Path(__file__).resolve().parents[2]


def fence() -> trimesh.Trimesh:
    """An L of two 40 mm boards, 500 mm tall: 600 mm along x, 300 mm along -y (mm)."""
    a = trimesh.creation.box(extents=[600, 40, 500]).apply_translation([0, 0, 250])
    b = trimesh.creation.box(extents=[40, 300, 500]).apply_translation([-280, -150, 250])
    return trimesh.util.concatenate([a, b])


def column() -> trimesh.Trimesh:
    """A round column, 60 mm in radius and 0.9 m tall, standing on z = 0 (metres)."""
    return trimesh.creation.cylinder(radius=0.06, height=0.9, sections=24).apply_translation(
        [0.0, 0.0, 0.45]
    )


def cell_data(**fence_keys: object) -> dict:
    return {
        "format": "furniplan-cell",
        "format_version": "1.2",
        "name": "fenced",
        "arms": {
            "A": {"model": "ur5", "base": [0.5, 0.0, 0.25], "pedestal_m": 0.25},
            "B": {"model": "ur5", "base": [-0.5, 0.0, 0.25], "pedestal_m": 0.25},
        },
        "obstacles": [
            {"name": "fence", "mesh": "fence.stl", "units": "mm", "centre_m": [0.0, 0.75, 0.0],
             **fence_keys},
            {"name": "column", "mesh": "meshes/column.stl", "centre_m": [0.0, -0.75, 0.0],
             "yaw_deg": 30.0},
        ],
    }  # fmt: skip


def write_cell(folder: Path, data: dict) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "meshes").mkdir(exist_ok=True)
    fence().export(folder / "fence.stl")
    column().export(folder / "meshes" / "column.stl")
    path = folder / "cell.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def cell_file(tmp_path_factory) -> Path:
    return write_cell(tmp_path_factory.mktemp("cell"), cell_data())


def _inside(points: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    return np.any(
        [np.all((points >= lo - 1e-9) & (points <= hi + 1e-9), axis=1) for lo, hi in boxes],
        axis=0,
    )


@pytest.mark.parametrize("make", [fence, column], ids=["fence", "column"])
def test_the_cover_holds_the_mesh_in_a_few_boxes(make) -> None:
    mesh = make()
    if make is fence:
        mesh.apply_scale(1e-3)
    boxes = box_cover(mesh)
    assert 1 <= len(boxes) <= MAX_COVER_BOXES
    rng = np.random.default_rng(0)
    inner = trimesh.sample.volume_mesh(mesh, 5000) if mesh.is_volume else np.zeros((0, 3))
    points = np.vstack([mesh.vertices, mesh.sample(20000, seed=0), inner])
    assert _inside(points, boxes).all()
    # Within two grid cells' diagonal of the mesh (3 cm cells), and within its bounds.
    lo, hi = mesh.bounds
    assert np.all(boxes[:, 0] >= lo - 1e-9) and np.all(boxes[:, 1] <= hi + 1e-9)
    far = rng.uniform(lo - 0.2, hi + 0.2, (4000, 3))
    near = trimesh.proximity.signed_distance(mesh, far) > -2 * 0.03 * np.sqrt(3)
    assert not np.any(_inside(far, boxes) & ~near)


def test_a_slanted_plate_is_covered_by_more_boxes_than_one_but_at_most_the_cap() -> None:
    """A 1 m plate turned 30 degrees in its own frame: a staircase, coarsened to the cap."""
    plate = trimesh.creation.box(extents=[1.0, 0.01, 0.4])
    plate.apply_transform(trimesh.transformations.rotation_matrix(np.radians(30), [0, 0, 1]))
    boxes = box_cover(plate)
    assert 1 < len(boxes) <= MAX_COVER_BOXES
    assert _inside(plate.sample(20000, seed=1), boxes).all()


def test_a_cell_with_meshes_reads_and_round_trips_without_its_files(cell_file: Path) -> None:
    cell = load_cell(cell_file)
    assert [m.name for m in cell.meshes] == ["fence", "column"] and cell.obstacles == ()
    f, c = cell.meshes
    # The fence in metres at its place: its foot at (0, 0.75), 0.5 m tall.
    world = f.vertices_m + f.T_world_mesh[:3, 3]
    np.testing.assert_allclose(world.min(axis=0), [-0.3, 0.45, 0.0], atol=1e-9)
    np.testing.assert_allclose(world.max(axis=0), [0.3, 0.77, 0.5], atol=1e-9)
    assert len(f.cover) == 2 and len(cell.fixed_boxes) == len(f.cover) + len(c.cover)
    record = json.loads(json.dumps(cell_to_dict(cell)))
    jsonschema.validate(record, cell_schema())
    assert record["format_version"] == "1.2" and "vertices_m" in record["obstacles"][0]["mesh"]
    back = cell_from_dict(record)  # no folder: the record holds the meshes themselves
    for a, b in zip(cell.meshes, back.meshes, strict=True):
        assert a.name == b.name
        np.testing.assert_allclose(a.T_world_mesh, b.T_world_mesh, atol=1e-12)
        np.testing.assert_array_equal(a.vertices_m, b.vertices_m)
        np.testing.assert_array_equal(a.faces, b.faces)
        for x, y in zip(a.cover, b.cover, strict=True):
            np.testing.assert_allclose(x.T_world_box, y.T_world_box, atol=1e-12)
            np.testing.assert_allclose(x.half_extents_m, y.half_extents_m, atol=1e-12)
    assert cell_to_dict(back) == record


def _binary_stl(path: Path, triangles: np.ndarray) -> None:
    data = b"\0" * 80 + struct.pack("<I", len(triangles))
    for t in triangles:
        data += struct.pack("<12fH", 0, 0, 0, *np.ravel(t), 0)
    path.write_bytes(data)


def _refused(tmp_path: Path, data: dict, words: str, prepare=None) -> None:
    path = write_cell(tmp_path, data)
    if prepare is not None:
        prepare(tmp_path)
    with pytest.raises(CellFileError) as err:
        load_cell(path)
    text = " ".join(str(err.value).split())
    assert text.startswith(f"cell file {path}: obstacles[0].mesh"), text
    assert words in text, text


def test_a_missing_mesh_file_is_refused_naming_the_field_and_the_file(tmp_path: Path) -> None:
    _refused(tmp_path, cell_data(mesh="gone.stl"), f"{tmp_path / 'gone.stl'}")


def test_an_unreadable_mesh_file_is_refused(tmp_path: Path) -> None:
    def garbage(folder: Path) -> None:
        (folder / "fence.stl").write_bytes(b"solid x\n this is not a facet \nendsolid")

    _refused(tmp_path, cell_data(), "fence.stl", garbage)


def test_an_empty_mesh_is_refused(tmp_path: Path) -> None:
    _refused(tmp_path, cell_data(), "holds no triangles",
             lambda f: _binary_stl(f / "fence.stl", np.zeros((0, 3, 3))))  # fmt: skip


def test_a_mesh_with_nan_is_refused(tmp_path: Path) -> None:
    bad = fence().triangles.copy()
    bad[3, 1, 2] = np.nan
    _refused(tmp_path, cell_data(), "not a number", lambda f: _binary_stl(f / "fence.stl", bad))


def test_a_mesh_over_an_arms_base_is_refused(tmp_path: Path) -> None:
    """The fence moved onto arm A's pedestal: its corner board crosses it."""
    _refused(tmp_path, cell_data(centre_m=[0.78, 0.1, 0.0]), "stands in arm A's base")


def test_a_mesh_over_the_face_cap_and_a_bad_unit_are_refused(tmp_path: Path) -> None:
    from furniplan.cell import MAX_FACES

    big = trimesh.creation.icosphere(subdivisions=6, radius=100.0)  # 81920 faces
    assert len(big.faces) > MAX_FACES
    _refused(tmp_path, cell_data(), "triangles, over the",
             lambda f: big.export(f / "fence.stl"))  # fmt: skip
    path = write_cell(tmp_path / "units", cell_data(units="inch"))
    with pytest.raises(CellFileError, match=r"obstacles\[0\]\.units"):
        load_cell(path)


def test_the_cli_refuses_a_bad_mesh_without_a_traceback(tmp_path: Path, capsys) -> None:
    path = write_cell(tmp_path, cell_data(mesh="gone.stl"))
    assert run_command(["cell", "check", str(path)]) == 1
    out = capsys.readouterr()
    text = " ".join((out.err + out.out).split())
    assert "Traceback" not in text and "obstacles[0].mesh: the mesh file" in text


def test_cell_check_draws_the_meshes_and_their_covers(cell_file: Path, tmp_path, capsys) -> None:
    png = tmp_path / "cell.png"
    assert run_command(["cell", "check", str(cell_file), "--out", str(png)]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "obstacles: 2" in out and "mesh 'fence': 24 triangles" in out
    assert "goes round 2 boxes covering it" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


@pytest.fixture(scope="module")
def planned(cell_file: Path, tmp_path_factory):
    """The shipped box planned in the cell: both arms place its parts."""
    outcome = plan_path(ROOT / "examples" / "box", units="mm", site=Site(load_cell(cell_file)))
    path = write_plan(outcome.plan, tmp_path_factory.mktemp("box") / "plan.json",
                      outcome.assembly)  # fmt: skip
    return outcome.plan, outcome.assembly, path


def test_a_plan_in_the_cell_passes_the_checker_and_the_simulator(planned) -> None:
    plan, assembly, path = planned
    assert plan.status == "planned"
    back = read_plan(path)  # from plan.json alone: the meshes are in its cell record
    result = check_two_arm_plan(back, assembly)
    assert result.ok, result.problems
    report = validate_plan(back, assembly)
    assert report.ok, report.summary()


def test_the_checker_judges_by_the_mesh_not_its_cover(planned) -> None:
    """The checker's obstacle is the mesh itself: a ball in the cover's corner but
    clear of the round column does not meet it; one on its surface does."""
    plan, _, _ = planned
    walls = cell_obstacles(plan)
    column_wall = walls["obstacle 'column'"]
    assert column_wall.model.num_tris == len(column().faces)
    (box,) = load_cell_of(plan).meshes[1].cover
    T = box.T_world_box
    corner = T[:3, :3] @ (0.97 * box.half_extents_m * np.array([1, 1, 0])) + T[:3, 3]
    ball = coal.Sphere(0.005)
    request, wt = coal.CollisionRequest(), transform3s(column_wall.T_world_box)
    for centre, meets in ((corner, False), (column_wall.T_world_box[:3, 3] + [0.06, 0, 0.3], True)):
        hit = coal.collide(column_wall.model, wt, ball, transform3s(_at(centre)), request,
                           coal.CollisionResult())  # fmt: skip
        assert bool(hit) == meets, centre


def load_cell_of(plan):
    from furniplan.cell import plan_cell

    return plan_cell(plan)


def _at(p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def test_the_checker_catches_an_arm_moved_into_the_mesh(planned, tmp_path: Path) -> None:
    """The column's record moved under arm A's flange halfway through its first
    transit: the replay finds the arm in the mesh."""
    from furniplan.robot import ArmKinematics, arm_model

    plan, assembly, path = planned
    data = json.loads(path.read_text())
    seg = next(s for st in data["steps"] for s in st["segments"] if s["arm"] == "A")
    q = np.array(seg["q_rad"][len(seg["q_rad"]) // 2])
    kin = ArmKinematics(arm_model("ur5"), np.array(data["workcell"]["T_world_base"]["A"]))
    x, y, _ = kin.flange(q)[:3, 3]
    moved = copy.deepcopy(data)
    moved["workcell"]["cell"]["obstacles"][1]["centre_m"] = [float(x), float(y), 0.0]
    result = check_two_arm_plan(plan_from_dict(moved), assembly)
    assert not result.ok
    assert any("obstacle 'column'" in p for p in result.problems), result.problems


def test_the_exports_carry_the_meshes(planned, tmp_path: Path) -> None:
    plan, assembly, path = planned
    export_plan(path, "urdf", tmp_path / "urdf")
    urdf = (tmp_path / "urdf" / "cell.urdf").read_text()
    assert 'filename="meshes/obstacle_mesh_0.stl"' in urdf and "obstacle_mesh_1" in urdf
    stl = trimesh.load(tmp_path / "urdf" / "meshes" / "obstacle_mesh_1.stl")
    assert len(stl.faces) == len(column().faces)
    export_plan(path, "mjcf", tmp_path / "mjcf", assembly=assembly)
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "mjcf" / "scene.xml"))
    bodies = [model.body(b).name for b in range(model.nbody)]
    assert "obstacle_mesh0" in bodies and "obstacle_mesh1" in bodies
    again = plan_to_dict(read_plan(path), assembly)
    assert again["workcell"]["cell"] == json.loads(path.read_text())["workcell"]["cell"]


def test_a_mesh_file_that_is_a_folder_is_refused(tmp_path: Path) -> None:
    path = write_cell(tmp_path, cell_data(mesh="meshes"))
    with pytest.raises(CellFileError) as err:
        load_cell(path)
    text = " ".join(str(err.value).split())
    assert text.startswith(f"cell file {path}: obstacles[0].mesh: the mesh file"), text
    assert str(tmp_path / "meshes") in text, text


def _inline(**keys: object) -> dict:
    data = cell_data()
    data["obstacles"] = [{"name": "plate", **keys}]
    return data


@pytest.mark.parametrize(
    ("keys", "field", "words"),
    [
        (
            {"mesh": {"vertices_m": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "faces": [[0, 1, 3]]}},
            "obstacles[0].mesh",
            "a face names vertex 3, of 3",
        ),
        (
            {
                "mesh": {"vertices_m": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "faces": [[0, 1, 2]]},
                "units": "mm",
            },
            "obstacles[0].units",
            "only a mesh file has units",
        ),
        (
            {"mesh": {"vertices_m": [[0, 0, 0], [1, 0, 0], [2, 0, 0]], "faces": [[0, 1, 2]]}},
            "obstacles[0].mesh",
            "the mesh holds no triangles",
        ),
        (
            {"mesh": {"vertices_m": [[0, 0, 0], [1, 0, 0], [0, 1, 0]]}},
            "obstacles[0].mesh",
            "'faces' is missing",
        ),
    ],
    ids=["face", "units", "flat", "no-faces"],
)
def test_an_inline_mesh_that_is_malformed_is_refused(keys, field, words) -> None:
    with pytest.raises(CellFileError) as err:
        cell_from_dict(_inline(**keys), source="plan 'x': workcell.cell")
    text = " ".join(str(err.value).split())
    assert text.startswith(f"plan 'x': workcell.cell: {field}"), text
    assert words in text, text
