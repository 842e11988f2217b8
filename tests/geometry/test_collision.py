"""CollisionWorld on real trimesh solids and on the IKEA models."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from fixtures_geometry import assembly_in_place, box

from furniplan.config import Tolerances
from furniplan.geometry import CollisionWorld, eroded, make_pose, translation_pose, winding_numbers

IKEA = Path(__file__).resolve().parents[3] / "shared" / "data" / "ikea-dev"
TOL = Tolerances()


assembly = assembly_in_place


def moved(world: CollisionWorld, name: str, offset) -> np.ndarray:
    """The final pose of ``name`` translated by ``offset``."""
    return translation_pose(offset) @ world.assembly.part(name).T_world_part


@pytest.fixture(scope="module")
def two_boxes() -> CollisionWorld:
    """Two 0.1 m cubes touching face to face at x = 0, resting on the floor."""
    return CollisionWorld(
        assembly(
            {
                "a": box((0.1, 0.1, 0.1), (-0.05, 0.0, 0.05)),
                "b": box((0.1, 0.1, 0.1), (0.05, 0.0, 0.05)),
            }
        )
    )


def test_touching_boxes_do_not_collide_but_pushed_in_do(two_boxes: CollisionWorld) -> None:
    w = two_boxes
    a0 = w.assembly.part("a").T_world_part
    assert not w.penetrates("a", a0, ["b"])
    assert not w.penetrates("b", w.assembly.part("b").T_world_part, ["a"])
    assert w.penetrates("a", moved(w, "a", (0.005, 0, 0)), ["b"])
    assert w.colliding_with("a", moved(w, "a", (0.005, 0, 0)), ["b", "a"]) == ("b",)
    # Sinking less than collision_m is tolerated, more is not.
    assert not w.penetrates("a", moved(w, "a", (0.5 * TOL.collision_m, 0, 0)), ["b"])
    assert w.penetrates("a", moved(w, "a", (3 * TOL.collision_m, 0, 0)), ["b"])
    assert w.pair_notes == {}


def test_sliding_along_a_face_is_free(two_boxes: CollisionWorld) -> None:
    w = two_boxes
    path = np.array([moved(w, "a", (0, dy, 0)) for dy in (0.0, 0.08, 0.3)])
    assert w.path_free("a", path, ["b"]) is None
    # The same slide pressed 1 mm into b collides on the first segment.
    pressed = np.array([moved(w, "a", (0.001, dy, 0)) for dy in (0.0, 0.08, 0.3)])
    assert w.path_free("a", pressed, ["b"]) == 0


def test_distance_matches_geometry(two_boxes: CollisionWorld) -> None:
    w = two_boxes
    assert w.distance("a", w.assembly.part("a").T_world_part, ["b"]) == pytest.approx(0.0, abs=1e-9)
    assert w.distance("a", moved(w, "a", (-0.05, 0, 0)), ["b"]) == pytest.approx(0.05, abs=1e-9)
    # Edge to edge across a diagonal gap of (0.03, 0.04): 0.05.
    assert w.distance("a", moved(w, "a", (-0.03, -0.14, 0)), ["b"]) == pytest.approx(0.05, 1e-9)
    assert w.distance("a", moved(w, "a", (0.02, 0, 0)), ["b"]) == 0.0
    # Rotated 45 degrees about z around its centre: a corner reaches x = -0.05 + 0.05*sqrt(2).
    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    T = make_pose(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]), (-0.2, 0.0, 0.05))
    assert w.distance("a", T, ["b"]) == pytest.approx(0.2 - 0.05 * np.sqrt(2), abs=1e-9)
    assert w.distance("a", T, []) == np.inf
    checks = w.checks
    w.distance("a", T, ["b"])
    assert w.checks > checks


def test_floor(two_boxes: CollisionWorld) -> None:
    w = two_boxes
    assert not w.below_floor("a", w.assembly.part("a").T_world_part)
    assert not w.below_floor("a", moved(w, "a", (0, 0, -0.5 * TOL.collision_m)))
    assert w.below_floor("a", moved(w, "a", (0, 0, -0.001)))
    down = np.array([moved(w, "a", (-0.2, 0, 0)), moved(w, "a", (-0.2, 0, -0.05))])
    assert w.path_free("a", down, ["b"]) == 0
    assert w.path_free("a", down, ["b"], floor=False) is None


def test_part_inside_another_collides() -> None:
    w = CollisionWorld(
        assembly(
            {"big": box((0.3, 0.3, 0.3), (0, 0, 0.15)), "small": box((0.02,) * 3, (0.5, 0, 0.01))}
        )
    )
    inside = translation_pose((0.0, 0.0, 0.15))
    assert w.penetrates("small", inside, ["big"])
    # And the other way round: the big one moved over the small one.
    assert w.penetrates("big", translation_pose((0.5, 0.0, 0.05)), ["small"])


@pytest.fixture(scope="module")
def peg_in_block() -> CollisionWorld:
    """A 0.1 m block and an 8 mm peg whose lower 10 mm overlaps the block in the model."""
    peg = trimesh.creation.cylinder(radius=0.004, height=0.05, sections=32)
    return CollisionWorld(
        assembly(
            {
                "block": box((0.1, 0.1, 0.1), (0, 0, 0.05)),
                "peg": peg.apply_translation((0, 0, 0.1 + 0.025 - 0.01)),
            }
        )
    )


def test_model_overlap_allows_withdrawal_only(peg_in_block: CollisionWorld) -> None:
    w = peg_in_block
    assert w.pair_notes[("peg", "block")] == "carved"
    assert not w.penetrates("peg", w.assembly.part("peg").T_world_part, ["block"])
    assert not w.penetrates("block", w.assembly.part("block").T_world_part, ["peg"])
    up = np.array([moved(w, "peg", (0, 0, dz)) for dz in (0.0, 0.1)])
    assert w.path_free("peg", up, ["block"]) is None
    assert w.blockers_along("peg", np.array([0, 0, 1.0]), 0.2, ["block"]) == frozenset()
    # Sideways into material, and deeper than the model has it, both collide.
    assert w.penetrates("peg", moved(w, "peg", (0.002, 0, 0)), ["block"])
    assert w.penetrates("peg", moved(w, "peg", (0, 0, -0.002)), ["block"])
    assert w.blockers_along("peg", np.array([1.0, 0, 0]), 0.2, ["block"]) == {"block"}
    # Once withdrawn the peg may move sideways above the block.
    lifted = np.array([moved(w, "peg", (0, 0, 0.011)), moved(w, "peg", (0.2, 0, 0.011))])
    assert w.path_free("peg", lifted, ["block"]) is None
    # The block, seen moving, has the peg's overlap carved out of the peg: it may drop away.
    assert w.blockers_along("block", np.array([0, 0, -1.0]), 0.2, ["peg"]) == frozenset()
    assert w.blockers_along("block", np.array([0, 1.0, 0]), 0.2, ["peg"]) == {"peg"}


def test_a_turned_world_honours_the_same_overlap_turned(peg_in_block: CollisionWorld) -> None:
    """A resting pose turns every part alike: the carving made for the model as loaded
    serves the turned world too, withdrawal free along the turned axis only."""
    quarter = make_pose(np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]]), (0, 0, 0.05))
    turned = CollisionWorld(peg_in_block.assembly.transformed(quarter))
    assert turned.pair_notes[("peg", "block")] == "carved"
    out = quarter[:3, :3] @ np.array([0, 0, 1.0])  # the peg's way out, turned
    side = quarter[:3, :3] @ np.array([1.0, 0, 0])
    assert not turned.penetrates("peg", turned.assembly.part("peg").T_world_part, ["block"])
    assert turned.blockers_along("peg", out, 0.2, ["block"]) == frozenset()
    assert turned.blockers_along("peg", side, 0.2, ["block"]) == {"block"}
    assert turned.blockers_along("peg", -out, 0.2, ["block"]) == {"block"}


def test_no_tunnelling_through_a_thin_panel() -> None:
    w = CollisionWorld(
        assembly(
            {
                "panel": box((0.018, 0.6, 0.6), (0, 0, 0.3)),
                "plate": box((0.018, 0.2, 0.2), (-0.3, 0, 0.3)),
            }
        )
    )
    start = w.assembly.part("plate").T_world_part
    # One long step straight through the panel: both end poses are free.
    through = np.array([start, translation_pose((0.6, 0, 0)) @ start])
    assert not w.penetrates("plate", through[0], ["panel"])
    assert not w.penetrates("plate", through[1], ["panel"])
    assert w.path_free("plate", through, ["panel"]) == 0
    # A path going round first, then through on its third segment.
    around = np.array(
        [start, translation_pose((0, 0, 0.5)) @ start, translation_pose((0.6, 0, 0.5)) @ start]
    )
    assert w.path_free("plate", around, ["panel"]) is None
    via = np.concatenate([around, [translation_pose((0.6, 0, 0)) @ start, start]])
    assert w.path_free("plate", via, ["panel"]) == 3


def test_corner_graze_between_steps_is_caught(two_boxes: CollisionWorld) -> None:
    """Corners clipping by 0.5 mm for 1.4 mm of a 1.1 m diagonal move (steps are 5 cm)."""
    w = two_boxes
    b = w.assembly.part("b").centroid
    k = 0.2 - 0.001

    def at(s: float) -> np.ndarray:
        return translation_pose(b + np.array([s, k - s, 0.0]))

    assert w.step_m == pytest.approx(0.05)
    assert w.penetrates("a", at(k / 2), ["b"])
    assert not w.penetrates("a", at(-0.3), ["b"]) and not w.penetrates("a", at(0.5), ["b"])
    assert w.path_free("a", np.array([at(-0.3), at(0.5)]), ["b"]) == 0
    # The same move 1 mm further out passes the corner cleanly.
    clear = [translation_pose(T[:3, 3] + [0.001, 0.001, 0]) for T in (at(-0.3), at(0.5))]
    assert w.path_free("a", np.array(clear), ["b"]) is None


def test_rotation_sweeps_are_checked() -> None:
    """A 0.6 m bar turned 90 degrees in one segment hits a post standing in its arc."""
    w = CollisionWorld(
        assembly(
            {
                "bar": box((0.6, 0.02, 0.02), (0, 0, 0.5)),
                "post": box((0.02, 0.02, 1.0), (0.2, 0.2, 0.5)),
            }
        )
    )
    T0 = w.assembly.part("bar").T_world_part
    c, s = np.cos(np.pi / 2), np.sin(np.pi / 2)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    T1 = make_pose(Rz, T0[:3, 3])
    assert not w.penetrates("bar", T0, ["post"]) and not w.penetrates("bar", T1, ["post"])
    assert w.path_free("bar", np.array([T0, T1]), ["post"]) == 0
    T1_back = make_pose(Rz.T, T0[:3, 3])  # turning the other way misses the post
    assert w.path_free("bar", np.array([T0, T1_back]), ["post"]) is None


def test_blockers_in_a_u() -> None:
    """A box in a U open at the top and along y: free up and along y, blocked elsewhere."""
    w = CollisionWorld(
        assembly(
            {
                "left": box((0.02, 0.2, 0.2), (-0.07, 0, 0.1)),
                "right": box((0.02, 0.2, 0.2), (0.07, 0, 0.1)),
                "bottom": box((0.12, 0.2, 0.02), (0, 0, 0.01)),
                "inner": box((0.1, 0.1, 0.1), (0, 0, 0.07)),
            }
        )
    )
    others = ["left", "right", "bottom"]
    expect = {
        (0, 0, 1): set(),
        (0, 1, 0): set(),
        (0, -1, 0): set(),
        (0, 0, -1): {"bottom"},
        (1, 0, 0): {"right"},
        (-1, 0, 0): {"left"},
        (1, 0, -1): {"right", "bottom"},
    }
    for d, blockers in expect.items():
        assert w.blockers_along("inner", np.array(d, float), 0.5, others) == blockers, d
    # Short of reaching the right wall nothing blocks (the gap is 1 cm).
    assert w.blockers_along("inner", np.array([1.0, 0, 0]), 0.009, others) == frozenset()


def test_eroded_mesh_is_an_inward_offset() -> None:
    b = box((0.1, 0.2, 0.3), (0, 0, 0))
    e = eroded(b, 1e-3)
    assert np.allclose(e.bounds, b.bounds + np.array([[1e-3] * 3, [-1e-3] * 3]))
    assert e.volume == pytest.approx(0.098 * 0.198 * 0.298)
    # An L-shaped solid (a concave edge) shrinks by the offset on every face.
    L = trimesh.boolean.union(
        [box((0.1, 0.02, 0.1), (0, 0, 0)), box((0.02, 0.1, 0.1), (-0.04, 0.04, 0))],
        engine="manifold",
    )
    eL = eroded(L, 1e-3)
    assert eL.volume < L.volume - 0.9e-3 * L.area
    w = winding_numbers(np.array([[0.0, 0.0, 0.0], [0.0, 0.05, 0.0]]), L.triangles)
    assert w == pytest.approx([1.0, 0.0], abs=1e-9)


def _ikea_models() -> list[Path]:
    return sorted(p for p in IKEA.iterdir() if p.is_dir()) if IKEA.is_dir() else []


@pytest.mark.skipif(not IKEA.is_dir(), reason="IKEA data not present")
@pytest.mark.parametrize("folder", _ikea_models(), ids=lambda p: p.name)
def test_ikea_parts_do_not_penetrate_at_their_final_poses(folder: Path) -> None:
    from furniplan.blueprint import load_assembly

    asm = load_assembly(folder, units="m")
    w = CollisionWorld(asm)
    for p in asm.parts:
        assert not w.penetrates(p.name, p.T_world_part, asm.names), p.name
        assert not w.below_floor(p.name, p.T_world_part), p.name
    # Every overlap found in the model is honoured by a carving, not by ignoring it.
    assert all(n.startswith("carved") for n in w.pair_notes.values()), w.pair_notes
