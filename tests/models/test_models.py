"""The parametric furniture generators: geometry, contacts, files and the shipped examples."""

from __future__ import annotations

import itertools
from pathlib import Path

import coal
import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from furniplan.blueprint import load_assembly
from furniplan.errors import ConfigError
from furniplan.models import (
    MODELS,
    bookshelf_options_for_parts,
    build_model,
    make_model,
    model_contacts,
    write_model,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SHIPPED = ("box", "table", "bookshelf")
TOUCH_MM = 0.1
ARM_BASES_MM = np.array([[500.0, 0.0, 250.0], [-500.0, 0.0, 250.0]])
ARM_REACH_MM = 850.0

CASES = [
    ("box", {}),
    ("box", {"width": 250, "depth": 450, "height": 200, "thickness": 12}),
    ("table", {}),
    ("table", {"width": 300, "leg": 30, "trim_thickness": 12, "trim_height": 80}),
    ("bookshelf", {}),
    ("bookshelf", {"columns": 3, "shelves": 7, "back": 1}),
    ("bookshelf", {"shelves": 0}),
    ("cabinet", {}),
    ("cabinet", {"back_thickness": 9, "groove_depth": 5, "back_inset": 30}),
    ("drawer", {}),
    ("drawer", {"overhang": 0}),
]
CASE_IDS = [f"{n}-{i}" for i, (n, _) in enumerate(CASES)]


def _bvh(mesh: trimesh.Trimesh) -> coal.BVHModelOBBRSS:
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(mesh.faces), len(mesh.vertices))
    model.addVertices(np.asarray(mesh.vertices, dtype=np.float64))
    model.addTriangles(np.asarray(mesh.faces, dtype=np.int64))
    model.endModel()
    return model


def _distances(parts: dict[str, trimesh.Trimesh]) -> dict[tuple[str, str], float]:
    """Surface distance of every pair of parts (coal), keyed by sorted names."""
    models = {name: _bvh(mesh) for name, mesh in parts.items()}
    eye = coal.Transform3s()
    out = {}
    for a, b in itertools.combinations(sorted(parts), 2):
        result = coal.DistanceResult()
        coal.distance(models[a], eye, models[b], eye, coal.DistanceRequest(), result)
        out[(a, b)] = max(0.0, result.min_distance)
    return out


def _overlap_volume(a: trimesh.Trimesh, b: trimesh.Trimesh) -> float:
    lo, hi = np.maximum(a.bounds[0], b.bounds[0]), np.minimum(a.bounds[1], b.bounds[1])
    if np.any(hi < lo):
        return 0.0
    with np.errstate(invalid="ignore", divide="ignore"):  # empty results have no centroid
        common = trimesh.boolean.intersection([a, b], engine="manifold")
        return float(common.volume) if len(common.faces) else 0.0


def _touching_area(a: trimesh.Trimesh, b: trimesh.Trimesh, seed: int = 0) -> float:
    """Estimated area of b's surface lying on a's surface (mm^2); 0 for edge or point contact."""
    points, _ = trimesh.sample.sample_surface(b, 4000, seed=seed)
    _, gap, _ = trimesh.proximity.closest_point(a, points)
    return float(b.area * np.mean(gap < 1e-6))


# ---- names ----------------------------------------------------------------


def test_registry_lists_the_families() -> None:
    assert set(MODELS) == {"box", "table", "bookshelf", "cabinet", "drawer"}
    for name, spec in MODELS.items():
        assert spec.name == name and spec.summary
        assert set(spec.ranges) == set(spec.options)
        for key, (kind, default, text) in spec.options.items():
            lo, hi = spec.ranges[key]
            assert isinstance(default, kind) and lo <= default <= hi and text, (name, key)


def test_box_part_names() -> None:
    assert list(make_model("box")) == ["bottom", "left", "front", "back", "right", "top"]


def test_table_part_names() -> None:
    legs = [f"leg_{fb}_{lr}" for fb in ("front", "back") for lr in ("left", "right")]
    trims = [f"trim_{s}" for s in ("front", "back", "left", "right")]
    assert sorted(make_model("table")) == sorted(["top", *legs, *trims])


def test_cabinet_and_drawer_part_names() -> None:
    assert sorted(make_model("cabinet")) == ["back", "bottom", "left", "right", "top"]
    assert sorted(make_model("drawer")) == ["back", "bottom", "face", "front", "left", "right"]


def test_bookshelf_part_names_follow_the_options() -> None:
    assert sorted(make_model("bookshelf")) == [
        "bottom",
        "left",
        "right",
        "shelf_1",
        "shelf_2",
        "top",
    ]
    names = set(make_model("bookshelf", columns=3, shelves=7, back=1))
    shelves = {f"shelf_{c}_{r}" for c, n in ((1, 3), (2, 2), (3, 2)) for r in range(1, n + 1)}
    expected = {"left", "right", "top", "bottom", "back", "divider_1", "divider_2"} | shelves
    assert names == expected


@pytest.mark.parametrize("n", [5, 10, 20, 50, 100])
def test_bookshelf_options_for_parts_give_that_many_parts(n: int) -> None:
    for back in (0, 1):
        options = bookshelf_options_for_parts(n, back=back)
        parts = make_model("bookshelf", **options)
        assert len(parts) == n
        assert 3 + options["columns"] + options["shelves"] + back == n


def test_bookshelf_options_for_too_few_parts() -> None:
    with pytest.raises(ConfigError, match="at least 5"):
        bookshelf_options_for_parts(4, back=1)


# ---- geometry ---------------------------------------------------------------


@pytest.mark.parametrize(("name", "options"), CASES, ids=CASE_IDS)
def test_parts_are_closed_and_rest_on_the_floor(name: str, options: dict) -> None:
    parts = make_model(name, **options)
    for part, mesh in parts.items():
        assert mesh.is_watertight and mesh.is_winding_consistent, part
        assert mesh.volume > 0.0, part
        assert mesh.bounds[0][2] >= 0.0, part
    points = np.vstack([m.vertices for m in parts.values()])
    assert points[:, 2].min() == 0.0
    np.testing.assert_allclose(points[:, :2].min(axis=0), -points[:, :2].max(axis=0))


@pytest.mark.parametrize(("name", "options"), CASES, ids=CASE_IDS)
def test_no_two_parts_overlap(name: str, options: dict) -> None:
    parts = make_model(name, **options)
    for a, b in itertools.combinations(parts, 2):
        assert _overlap_volume(parts[a], parts[b]) < 1e-3, (a, b)


@pytest.mark.parametrize(("name", "options"), CASES, ids=CASE_IDS)
def test_contacts_are_the_contacts_by_construction(name: str, options: dict) -> None:
    built = build_model(name, **options)
    distances = _distances(built.parts)
    touching = {pair for pair, gap in distances.items() if gap <= TOUCH_MM}
    assert touching == built.contacts
    # Parts not meant to touch stay clear of any contact tolerance.
    assert min(gap for pair, gap in distances.items() if pair not in touching) >= 5.0
    for a, b in built.contacts:
        assert _touching_area(built.parts[a], built.parts[b]) > 50.0, (a, b)


def test_box_and_table_contacts_by_hand() -> None:
    sides = ["left", "front", "back", "right"]
    box = {tuple(sorted((cap, s))) for cap in ("top", "bottom") for s in sides}
    box |= {tuple(sorted((a, b))) for a in ("left", "right") for b in ("front", "back")}
    assert model_contacts("box") == box
    table = {
        ("leg_front_left", "top"),
        ("leg_front_right", "top"),
        ("leg_back_left", "top"),
        ("leg_back_right", "top"),
        ("top", "trim_front"),
        ("top", "trim_back"),
        ("top", "trim_left"),
        ("top", "trim_right"),
        ("leg_front_left", "trim_front"),
        ("leg_front_right", "trim_front"),
        ("leg_back_left", "trim_back"),
        ("leg_back_right", "trim_back"),
        ("leg_front_left", "trim_left"),
        ("leg_back_left", "trim_left"),
        ("leg_front_right", "trim_right"),
        ("leg_back_right", "trim_right"),
    }
    assert model_contacts("table") == table


def test_internal_shelves_touch_only_their_walls() -> None:
    contacts = model_contacts("bookshelf", columns=2, shelves=3)
    assert {p for p in contacts if "shelf_1_1" in p} == {
        ("left", "shelf_1_1"),
        ("divider_1", "shelf_1_1"),
    }
    assert {p for p in contacts if "shelf_2_1" in p} == {
        ("divider_1", "shelf_2_1"),
        ("right", "shelf_2_1"),
    }
    parts = make_model("bookshelf", columns=2, shelves=3)
    top_underside = parts["top"].bounds[0][2]
    for name, mesh in parts.items():
        if name.startswith("shelf"):
            assert mesh.bounds[1][2] < top_underside


# Ranges narrowed for hypothesis where the full range is mostly rejected as too crowded.
_NARROWER = {("bookshelf", "shelves"): (0, 12), ("bookshelf", "columns"): (1, 4)}


@st.composite
def _model_options(draw: st.DrawFn) -> tuple[str, dict]:
    name = draw(st.sampled_from(sorted(MODELS)))
    spec = MODELS[name]
    options: dict = {}
    for key, (kind, _, _) in spec.options.items():
        lo, hi = _NARROWER.get((name, key), spec.ranges[key])
        if kind is int:
            options[key] = draw(st.integers(int(lo), int(hi)))
        else:
            options[key] = draw(st.floats(float(lo), float(hi), allow_nan=False))
    return name, options


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(_model_options())
def test_any_valid_options_give_a_sound_model(case: tuple[str, dict]) -> None:
    name, options = case
    try:
        built = build_model(name, **options)
    except ConfigError:
        assume(False)
        raise
    points = np.vstack([m.vertices for m in built.parts.values()])
    assert points[:, 2].min() == 0.0
    for part, mesh in built.parts.items():
        assert mesh.is_watertight and mesh.volume > 0.0, part
    distances = _distances(built.parts)
    touching = {pair for pair, gap in distances.items() if gap <= TOUCH_MM}
    assert touching == built.contacts
    assert min(gap for pair, gap in distances.items() if pair not in touching) >= 5.0
    for a, b in built.contacts:
        assert _overlap_volume(built.parts[a], built.parts[b]) < 1e-3, (a, b)


def test_an_internal_shelf_leaves_upward_only_after_what_is_above_it() -> None:
    parts = make_model("bookshelf")  # shelf_1 below shelf_2, below the top
    step = 18.0 / 2
    travel = np.arange(step, 450.0, step)

    def first_hit(name: str, present: list[str]) -> float | None:
        for dz in travel:
            moved = _moved(parts[name], (0, 0, float(dz)))
            if any(_overlap_volume(moved, parts[p]) > 1e-3 for p in present):
                return float(dz)
        return None

    others = [p for p in parts if p != "shelf_2"]
    assert first_hit("shelf_2", others) is not None
    assert first_hit("shelf_2", [p for p in others if p != "top"]) is None
    assert first_hit("shelf_1", [p for p in parts if p not in ("shelf_1", "top")]) is not None
    assert (
        first_hit("shelf_1", [p for p in parts if p not in ("shelf_1", "shelf_2", "top")]) is None
    )


@pytest.mark.slow
@pytest.mark.parametrize("n", [50, 100])
def test_large_bookshelves_are_sound(n: int) -> None:
    built = build_model("bookshelf", **bookshelf_options_for_parts(n, back=1))
    distances = _distances(built.parts)
    assert {p for p, gap in distances.items() if gap <= TOUCH_MM} == built.contacts
    for a, b in built.contacts:
        assert _overlap_volume(built.parts[a], built.parts[b]) < 1e-3, (a, b)


@pytest.mark.parametrize(
    ("name", "options"),
    [*((n, {}) for n in MODELS), ("bookshelf", bookshelf_options_for_parts(100))],
)
def test_every_point_is_within_an_arms_reach(name: str, options: dict) -> None:
    points = np.vstack([m.vertices for m in make_model(name, **options).values()])
    reach = np.linalg.norm(points[:, None, :] - ARM_BASES_MM[None], axis=2).min(axis=1)
    assert reach.max() < ARM_REACH_MM


# ---- the cabinet's captured back ----------------------------------------------


def _moved(mesh: trimesh.Trimesh, offset: tuple[float, float, float]) -> trimesh.Trimesh:
    return mesh.copy().apply_translation(offset)


def test_cabinet_back_is_captured_by_real_grooves() -> None:
    parts = make_model("cabinet")
    back = parts["back"]
    for side in ("left", "right", "bottom", "top"):
        assert len(parts[side].faces) > 12, side  # cut, not a plain box
    # The panel's edges lie inside the sides' outlines: it cannot be drawn out sideways.
    assert back.bounds[0][0] < parts["left"].bounds[1][0]
    assert back.bounds[1][0] > parts["right"].bounds[0][0]
    for offset in [(0, 3, 0), (0, -3, 0), (0, 10, 0), (3, 0, 0), (-3, 0, 0), (0, 0, 3)]:
        hit = sum(_overlap_volume(_moved(back, offset), m) for k, m in parts.items() if k != "back")
        assert hit > 10.0, offset
    for side in ("left", "right"):
        assert _overlap_volume(_moved(back, (0, 3, 0)), parts[side]) > 10.0, side


def test_cabinet_back_slides_up_the_grooves_once_the_top_is_off() -> None:
    parts = make_model("cabinet")
    back = parts["back"]
    rest = [m for k, m in parts.items() if k not in ("back", "top")]
    height = float(np.ptp(back.bounds[:, 2]))
    thinnest = float(np.ptp(back.bounds, axis=0).min())
    for dz in np.arange(0.0, height + 2 * thinnest, thinnest / 2):
        moved = _moved(back, (0, 0, float(dz)))
        assert sum(_overlap_volume(moved, m) for m in rest) < 1e-3, dz
    # Once clear of the carcass it goes anywhere.
    clear = _moved(back, (0, 0, height + 1.0))
    assert _distances({"back": clear, "left": parts["left"]})[("back", "left")] > 0.5


# ---- options ------------------------------------------------------------------


def test_unknown_model_lists_the_models() -> None:
    with pytest.raises(ConfigError) as info:
        make_model("sofa")
    assert "'sofa'" in str(info.value)
    for name in MODELS:
        assert name in str(info.value)


def test_unknown_option_lists_the_options_and_ranges() -> None:
    with pytest.raises(ConfigError) as info:
        make_model("box", colour=3)
    text = str(info.value)
    assert "'colour'" in text
    assert "width" in text and "100.0..600.0" in text and "thickness" in text


@pytest.mark.parametrize(
    ("name", "options", "named"),
    [
        ("box", {"width": 50}, "width"),
        ("box", {"thickness": "thick"}, "thickness"),
        ("box", {"height": float("nan")}, "height"),
        ("bookshelf", {"shelves": 2.5}, "shelves"),
        ("bookshelf", {"back": 2}, "back"),
        ("bookshelf", {"columns": True}, "columns"),
        ("box", {"width": 100, "thickness": 40}, "thickness"),
        ("table", {"trim_thickness": 40}, "trim_thickness"),
        ("bookshelf", {"shelves": 30}, "shelves"),
        ("bookshelf", {"columns": 12, "width": 400}, "columns"),
        ("cabinet", {"groove_depth": 15}, "groove_depth"),
        ("drawer", {"depth": 100, "face_thickness": 40, "thickness": 30}, "face_thickness"),
    ],
)
def test_bad_option_names_the_option(name: str, options: dict, named: str) -> None:
    with pytest.raises(ConfigError, match=f"'{named}'"):
        make_model(name, **options)


def test_options_from_text_are_parsed() -> None:
    from_text = make_model("bookshelf", width="500", shelves="3")
    from_numbers = make_model("bookshelf", width=500.0, shelves=3)
    assert list(from_text) == list(from_numbers)
    for name, mesh in from_text.items():
        np.testing.assert_array_equal(mesh.vertices, from_numbers[name].vertices)


# ---- files --------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(MODELS))
def test_written_files_reload_with_the_same_triangles(name: str, tmp_path: Path) -> None:
    parts = make_model(name)
    paths = write_model(name, tmp_path / name)
    assert [p.name for p in paths] == [f"{part}.stl" for part in parts]
    assert sorted(p.name for p in (tmp_path / name).iterdir()) == sorted(p.name for p in paths)
    for path, mesh in zip(paths, parts.values(), strict=True):
        assert path.stat().st_mode & 0o044 == 0o044  # readable like any written file
        data = path.read_bytes()
        assert len(data) == 84 + 50 * len(mesh.faces)  # binary STL
        loaded = trimesh.load_mesh(path, process=False)
        np.testing.assert_array_equal(loaded.triangles, mesh.triangles)


def test_write_refuses_a_folder_holding_other_files(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("keep me")
    (tmp_path / "shelf_9.stl").write_bytes(b"old part")
    with pytest.raises(ConfigError, match="not empty"):
        write_model("box", tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "shelf_9.stl"]
    paths = write_model("box", tmp_path, overwrite=True)
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted(["notes.txt", *(p.name for p in paths)])
    assert (tmp_path / "notes.txt").read_text() == "keep me"


def test_write_with_bad_options_touches_nothing(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="'height'"):
        write_model("box", tmp_path / "out", height=5)
    assert not (tmp_path / "out").exists()


def test_a_failed_write_leaves_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from furniplan.models import write as write_module

    real_export = write_module.export_stl
    calls = []

    def failing_export(mesh: trimesh.Trimesh) -> bytes:
        calls.append(1)
        if len(calls) == 4:
            raise OSError("disk full")
        return real_export(mesh)

    monkeypatch.setattr(write_module, "export_stl", failing_export)
    with pytest.raises(OSError, match="disk full"):
        write_model("box", tmp_path)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_examples_are_what_write_model_makes(name: str, tmp_path: Path) -> None:
    fresh = write_model(name, tmp_path / name)
    shipped = sorted((EXAMPLES / name).glob("*.stl"))
    assert [p.name for p in shipped] == sorted(p.name for p in fresh)
    for path in fresh:
        assert (EXAMPLES / name / path.name).read_bytes() == path.read_bytes(), path.name


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_examples_load_as_blueprints(name: str) -> None:
    assembly = load_assembly(EXAMPLES / name, units="mm")
    parts = make_model(name)
    assert assembly.names == tuple(sorted(parts))
    for part in assembly.parts:
        mesh = parts[part.name]
        assert part.volume_m3 == pytest.approx(mesh.volume * 1e-9, rel=1e-9)
        np.testing.assert_allclose(part.centroid, mesh.center_mass * 1e-3, atol=1e-9)


@pytest.mark.parametrize(("name", "options"), CASES, ids=CASE_IDS)
def test_project_contact_analysis_finds_the_contacts_by_construction(
    name: str, options: dict, tmp_path: Path
) -> None:
    contacts_module = pytest.importorskip("furniplan.geometry.contacts")
    write_model(name, tmp_path / name, **options)
    assembly = load_assembly(tmp_path / name, units="mm")
    graph = contacts_module.analyse_contacts(assembly)
    expected = model_contacts(name, **options)
    for part in assembly.names:
        by_construction = {b if a == part else a for a, b in expected if part in (a, b)}
        assert set(graph.neighbours(part)) == by_construction, part
    assert graph.warnings == ()
    for contact in graph.contacts:
        assert contact.overlap_m == 0.0 and contact.area_m2 > 0.0, (contact.a, contact.b)
