"""The statics of partial assemblies: contact patches, the quasi-static check, the
insertion push, and the MuJoCo confirmation agreeing with it.

Real meshes throughout: the shipped examples (STL in millimetres), blocks on slopes made
with trimesh, and an IKEA model when the shared data is there.
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import trimesh

from furniplan.blueprint import load_assembly
from furniplan.config import PlanConfig
from furniplan.errors import ConfigError
from furniplan.geometry import Assembly, analyse_contacts
from furniplan.sim.push_check import push_check
from furniplan.statics import (
    PYRAMID_EDGES,
    Load,
    Stage,
    StaticModel,
    check_stage,
    insertion_push,
    static_model,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
CONFIG = PlanConfig()
MU = CONFIG.friction
PUSH_N = CONFIG.insert_push_n


@cache
def example(name: str) -> StaticModel:
    return static_model(load_assembly(EXAMPLES / name, units="mm"), CONFIG)


def stage(present: str, fixed: str = "", loads: tuple[Load, ...] = ()) -> Stage:
    return Stage(frozenset(present.split()), frozenset(fixed.split()), loads)


def agree(model: StaticModel, st: Stage, friction: float = MU) -> bool:
    """The verdict, once MuJoCo is shown to give the same one."""
    verdict = check_stage(model, st, friction)
    sim = push_check(model, st, PlanConfig(friction=friction))
    assert sim.stays == verdict.stays, (verdict, sim.worst)
    return verdict.stays


def shelf_push(model: StaticModel, present: str) -> tuple[Load, ...]:
    """The push of the bookshelf's lower shelf going home against the left side (−x)."""
    return insertion_push(model, "shelf_1", frozenset(present.split()), np.array([-1.0, 0, 0]),
                          PUSH_N)  # fmt: skip


# ---------------------------------------------------------------- contact patches


def test_box_patches_cover_every_contact_with_its_area():
    model = example("box")
    graph = analyse_contacts(model.assembly)
    for c in graph.contacts:
        faces = [p for p in model.patches if {p.a, p.b} == {c.a, c.b}]
        assert faces and all(p.kind == "face" and p.frictional for p in faces)
        assert sum(p.area_m2 for p in faces) == pytest.approx(c.area_m2, rel=1e-6)
        for p in faces:
            assert np.linalg.norm(p.normal) == pytest.approx(1.0)
            assert float(p.normal @ c.normal) > 0.99  # from a to b, as the contact's
            # every corner in the plane through the centroid, across the normal
            assert np.abs((p.points - p.centroid) @ p.normal).max() < 1e-9
    floor = [p for p in model.patches if p.kind == "floor"]
    assert [p.b for p in floor] == ["bottom"]
    assert floor[0].area_m2 == pytest.approx(0.4 * 0.3, rel=1e-6)
    assert np.allclose(floor[0].normal, [0, 0, 1])


def test_floor_patches_follow_the_pose_the_assembly_is_given_in():
    on_its_side = example("bookshelf").assembly.transformed(_turn_onto_back())
    model = static_model(on_its_side, CONFIG)
    # lying on its back, every panel touches the floor
    assert sorted(p.b for p in model.patches if p.kind == "floor") == sorted(on_its_side.names)


def _turn_onto_back() -> np.ndarray:
    """A quarter turn about x that lays the bookshelf (250 mm deep) on its back face."""
    T = trimesh.transformations.rotation_matrix(math.pi / 2, [1, 0, 0])
    T[2, 3] = 0.125
    return T


# ---------------------------------------------------------------- shipped examples


def test_a_panel_alone_on_the_floor_stays():
    assert agree(example("bookshelf"), stage("bottom"))


def test_a_side_standing_on_the_bottom_stays_under_the_tops_push():
    model = example("box")
    push = insertion_push(model, "top", frozenset({"bottom", "left"}), np.array([0, 0, -1.0]),
                          PUSH_N)  # fmt: skip
    assert [ld.part for ld in push] == ["left"]
    assert np.allclose(push[0].force_n, [0, 0, -PUSH_N])
    assert agree(model, stage("bottom left", loads=push))


def test_a_tall_side_on_its_edge_tips_under_a_shelfs_push_unless_held():
    model = example("bookshelf")
    push = shelf_push(model, "bottom left")
    assert agree(model, stage("bottom left"))  # gravity alone: it stands
    verdict = check_stage(model, stage("bottom left", loads=push), MU)
    assert not verdict.stays and verdict.part == "left"
    assert "tips" in verdict.reason and "20.0 N push" in verdict.reason
    assert not agree(model, stage("bottom left", loads=push))
    assert agree(model, stage("bottom left", "left", push))
    assert not agree(model, stage("bottom left", "bottom", push))  # the wrong part held


def test_a_part_resting_on_nothing_falls():
    model = example("table")
    verdict = check_stage(model, stage("top"), MU)
    assert not verdict.stays and verdict.part == "top"
    assert "rests on nothing" in verdict.reason
    assert not agree(model, stage("top"))
    assert agree(model, stage("top", "top"))


def test_a_shelf_between_held_sides_is_not_held_by_a_squeeze():
    """Rigid statics alone would let the held sides squeeze the shelf as hard as friction
    needs; nothing squeezes it, and it slides down."""
    model = example("bookshelf")
    verdict = check_stage(model, stage("bottom left right shelf_1", "left right"), MU)
    assert not verdict.stays and verdict.part == "shelf_1"
    assert "slides on" in verdict.reason
    assert not agree(model, stage("bottom left right shelf_1", "left right"))
    assert agree(model, stage("bottom left right shelf_1", "shelf_1"))


def test_the_table_top_stands_on_its_legs_and_its_trims_unfastened_slide_out():
    table = example("table")
    legs_and_top = stage("leg_back_left leg_back_right leg_front_left leg_front_right top")
    assert agree(table, legs_and_top)
    # the trims hang between the legs under the top: nothing holds them but a squeeze
    finished = Stage(frozenset(table.assembly.names))
    verdict = check_stage(table, finished, MU)
    assert not verdict.stays and verdict.part is not None and verdict.part.startswith("trim")
    assert not agree(table, finished)


def test_the_box_walls_stand_under_the_push_of_its_top():
    box = example("box")
    walls = frozenset(box.assembly.names) - {"top"}
    push = insertion_push(box, "top", walls, np.array([0, 0, -1.0]), PUSH_N)
    assert agree(box, Stage(walls, loads=push))


def test_a_push_that_would_steady_a_part_is_not_counted_on():
    """A trim pressed against a held leg by the next leg's push would hang there by
    friction; but the push comes and goes, and before it comes the trim falls."""
    model = example("table")
    present = "leg_back_right leg_front_left leg_front_right trim_left"
    push = insertion_push(model, "leg_back_left", frozenset(present.split()),
                          np.array([0, -1.0, 0]), PUSH_N)  # fmt: skip
    assert [ld.part for ld in push] == ["trim_left"]
    verdict = check_stage(model, stage(present, "leg_front_left", push), MU)
    assert not verdict.stays and verdict.part == "trim_left"
    assert not agree(model, stage(present, "leg_front_left", push))


def test_parts_pushed_together_share_the_friction_as_they_are_pressed():
    """The bottom, pushed against a free side, slides only if both slide: the floor's
    friction under the two is shared in proportion to their weights, not their areas."""
    model = example("bookshelf")
    present = "bottom left shelf_2"
    push = insertion_push(model, "right", frozenset(present.split()), np.array([-1.0, 0, 0]),
                          PUSH_N)  # fmt: skip
    assert sorted(ld.part for ld in push) == ["bottom", "shelf_2"]
    assert agree(model, stage(present, "shelf_2", push))


# ---------------------------------------------------------------- the insertion push


def test_the_push_is_shared_by_the_faces_that_face_it_by_area():
    model = example("box")
    walls = frozenset(model.assembly.names) - {"top"}
    push = insertion_push(model, "top", walls, np.array([0, 0, -1.0]), PUSH_N)
    by_part = {ld.part: ld for ld in push}
    assert sorted(by_part) == ["back", "front", "left", "right"]
    assert np.allclose(sum(ld.force_n for ld in push), [0, 0, -PUSH_N])
    # the long walls' top faces (364 x 18 mm) against the short ones' (300 x 18 mm)
    ratio = by_part["front"].force_n[2] / by_part["left"].force_n[2]
    assert ratio == pytest.approx(364 / 300, rel=1e-6)
    assert by_part["left"].point_m[2] == pytest.approx(0.282)


def test_a_push_nothing_faces_does_not_reach_the_assembly():
    model = example("box")
    walls = frozenset(model.assembly.names) - {"top"}
    # sliding the top in sideways: its faces slide along the walls' tops
    assert insertion_push(model, "top", walls, np.array([1.0, 0, 0]), PUSH_N) == ()
    # a part touching none of those present pushes nothing
    assert insertion_push(model, "top", frozenset({"bottom"}), np.array([0, 0, -1.0]),
                          PUSH_N) == ()  # fmt: skip


# ---------------------------------------------------------------- the friction cone


def slope(tmp_path: Path, degrees: float, block=(0.05, 0.05, 0.05), yaw_deg=0.0) -> Assembly:
    """A fixed slab tilted by ``degrees`` with a block resting on it, seen turned by yaw."""
    tilt = trimesh.transformations.rotation_matrix(math.radians(degrees), [0, 1, 0])
    slab = trimesh.creation.box((0.4, 0.2, 0.02)).apply_transform(tilt)
    lift = (0.0, 0.0, 0.01 + block[2] / 2)
    rest = trimesh.creation.box(block).apply_translation(lift).apply_transform(tilt)
    folder = tmp_path / f"slope_{degrees}_{block[2]}"
    folder.mkdir()
    slab.export(folder / "slab.stl")
    rest.export(folder / "block.stl")
    turn = trimesh.transformations.rotation_matrix(math.radians(yaw_deg), [0, 0, 1])
    return load_assembly(folder, units="m").transformed(turn)


ON_SLOPE = Stage(frozenset({"slab", "block"}), frozenset({"slab"}))


def test_a_block_slides_down_a_slope_steeper_than_the_friction_angle(tmp_path):
    friction_angle = math.degrees(math.atan(MU))  # 26.6°
    steep = static_model(slope(tmp_path, friction_angle + 3.4), CONFIG)
    verdict = check_stage(steep, ON_SLOPE, MU)
    assert not verdict.stays and verdict.part == "block" and "slides" in verdict.reason
    assert not agree(steep, ON_SLOPE)
    assert check_stage(steep, ON_SLOPE, 0.7).stays  # a grippier surface holds it
    shallow = static_model(slope(tmp_path, friction_angle - 6.6), CONFIG)
    assert agree(shallow, ON_SLOPE)


@pytest.mark.parametrize("yaw_deg", [0.0, 11.25, 22.5, 37.0, 90.0, 161.0])
def test_the_linearised_cone_is_inscribed_whichever_way_the_slope_runs(tmp_path, yaw_deg):
    """Inside the pyramid's inscribed circle (μ cos(π/8)) it holds, beyond μ it slides,
    whatever the slope's direction against the pyramid's edges."""
    inscribed = math.degrees(math.atan(MU * math.cos(math.pi / PYRAMID_EDGES)))
    holds = static_model(slope(tmp_path, inscribed - 0.5, yaw_deg=yaw_deg), CONFIG)
    assert check_stage(holds, ON_SLOPE, MU).stays
    beyond = math.degrees(math.atan(MU)) + 0.5
    slides = static_model(slope(tmp_path, beyond, yaw_deg=yaw_deg), CONFIG)
    assert not check_stage(slides, ON_SLOPE, MU).stays


def test_a_tall_block_tips_on_a_slope_it_would_not_slide_down(tmp_path):
    # 15°: tan 0.27 within the friction, far beyond the block's 20 / 200 footprint
    model = static_model(slope(tmp_path, 15.0, block=(0.02, 0.02, 0.2)), CONFIG)
    verdict = check_stage(model, ON_SLOPE, MU)
    assert not verdict.stays and verdict.part == "block" and "tips" in verdict.reason
    assert not agree(model, ON_SLOPE)


# ---------------------------------------------------------------- overlap joints


def tenoned(tmp_path: Path, tenon: bool) -> StaticModel:
    """A shelf cantilevered from a side panel, its end butted against the side or with a
    6 mm thick tenon sunk 15 mm into it (the side's mortise is not modelled: an overlap)."""
    side = trimesh.creation.box((0.018, 0.3, 0.3)).apply_translation((0.009, 0, 0.15))
    shelf = trimesh.creation.box((0.3, 0.25, 0.018)).apply_translation((-0.15, 0, 0.2))
    if tenon:
        tongue = trimesh.creation.box((0.015, 0.2, 0.006)).apply_translation((0.0075, 0, 0.2))
        shelf = trimesh.boolean.union([shelf, tongue], engine="manifold")
    folder = tmp_path / ("tenon" if tenon else "butt")
    folder.mkdir()
    side.export(folder / "side.stl")
    shelf.export(folder / "shelf.stl")
    return static_model(load_assembly(folder, units="m"), CONFIG)


def test_a_tenon_holds_a_cantilevered_shelf_a_butt_joint_does_not(tmp_path):
    held_side = Stage(frozenset({"side", "shelf"}), frozenset({"side"}))
    joint = tenoned(tmp_path, tenon=True)
    (patch,) = [p for p in joint.patches if p.kind == "overlap"]
    assert patch.bilateral and not patch.frictional
    assert abs(patch.normal[2]) == pytest.approx(1.0)  # the tenon's thin direction
    assert patch.area_m2 == pytest.approx(0.015 * 0.2, rel=1e-3)
    assert check_stage(joint, held_side, MU).stays
    # the simulator does not model the joint: the pair does not collide there
    assert push_check(joint, held_side, CONFIG).not_colliding == (("shelf", "side"),)
    butt = tenoned(tmp_path, tenon=False)
    verdict = check_stage(butt, held_side, MU)
    assert not verdict.stays and verdict.part == "shelf"
    assert not agree(butt, held_side)


# ---------------------------------------------------------------- the forces' program


def test_the_least_squares_forces_match_a_bounded_least_squares_solver():
    from scipy.optimize import lsq_linear

    from furniplan.statics import least_squares_forces

    rng = np.random.default_rng(7)
    A = rng.normal(size=(6, 40))
    pressing = rng.random(40) < 0.7
    x0 = np.where(pressing, np.abs(rng.normal(size=40)), rng.normal(size=40))
    b = A @ x0
    cost = rng.uniform(0.1, 10.0, size=40)
    x = least_squares_forces(A, b, cost, pressing)
    assert x is not None and np.allclose(A @ x, b, atol=1e-6) and (x[pressing] >= 0).all()
    weight = 1e4  # the rows far above the costs
    stacked = np.vstack([weight * A, np.diag(np.sqrt(cost))])
    lower = np.where(pressing, 0.0, -np.inf)
    ref = lsq_linear(stacked, np.concatenate([weight * b, np.zeros(40)]), (lower, np.inf),
                     method="bvls").x  # fmt: skip
    assert np.allclose(x, ref, atol=1e-4)
    # rows no pressing forces can meet
    assert least_squares_forces(np.ones((1, 3)), np.array([-1.0]), np.ones(3),
                                np.ones(3, bool)) is None  # fmt: skip


# ---------------------------------------------------------------- inputs and outputs


def test_a_stage_naming_unknown_or_absent_parts_is_refused():
    model = example("box")
    with pytest.raises(ConfigError, match="no part named 'lid'"):
        check_stage(model, stage("bottom lid"), MU)
    with pytest.raises(ConfigError, match="held parts 'top' are not present"):
        check_stage(model, stage("bottom", "top"), MU)
    with pytest.raises(ConfigError, match="'top', is not yet present"):
        insertion_push(model, "top", frozenset({"top", "left"}), np.array([0, 0, -1.0]), 1.0)


def test_the_simulator_reports_every_part_and_holds_the_fixed_ones_still():
    model = example("bookshelf")
    push = shelf_push(model, "bottom left")
    sim = push_check(model, stage("bottom left", "left", push), CONFIG)
    assert [m.part for m in sim.motions] == ["bottom", "left"]
    assert sim.motions[1].point_m == 0.0 and sim.tolerance_m == CONFIG.tolerances.placement_m
    fell = push_check(model, stage("bottom left", loads=push), CONFIG)
    assert fell.worst is not None and fell.worst.part == "left"
    assert fell.worst.rotation_rad > 0.1 and fell.worst.point_m >= fell.worst.position_m


# ---------------------------------------------------------------- real furniture


def test_an_ikea_bookcase_through_its_contact_graph(shared_data):
    folder = shared_data / "ikea-dev" / "bookcase_expedit_0374"
    if not folder.is_dir():
        pytest.skip("the IKEA model is absent")
    assembly = load_assembly(folder, units="m")
    graph = analyse_contacts(assembly)
    model = static_model(assembly, CONFIG, graph)
    for c in graph.contacts:
        assert any({p.a, p.b} == {c.a, c.b} for p in model.patches), (c.a, c.b)
    for p in model.patches:
        assert np.isfinite(p.points).all() and np.linalg.norm(p.normal) == pytest.approx(1.0)
    every = Stage(frozenset(assembly.names))
    assert agree(model, every)  # it stands, finished, unfastened
    lowest = min(assembly.parts, key=lambda p: p.bounds[0, 2] + p.bounds[1, 2])
    assert check_stage(model, Stage(frozenset({lowest.name})), MU).stays


def test_an_ikea_chairs_rods_touch_along_lines(shared_data):
    folder = shared_data / "ikea-dev" / "chair_agne_0010"
    if not folder.is_dir():
        pytest.skip("the IKEA model is absent")
    model = static_model(load_assembly(folder, units="m"), CONFIG)
    edges = [p for p in model.patches if p.kind == "edge"]
    assert edges and all(len(p.points) >= 2 and p.area_m2 == 0.0 for p in edges)
    verdict = check_stage(model, Stage(frozenset(model.assembly.names)), MU)
    assert verdict.stays or verdict.part in model.assembly.names
