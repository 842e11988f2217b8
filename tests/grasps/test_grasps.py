"""Suction grasps on real meshes: the cup disc lies on an exposed flat face, the tool is free."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh
from matplotlib.path import Path as Polygon2D

from furniplan.blueprint import load_assembly
from furniplan.config import Tolerances
from furniplan.geometry import Assembly, Part, build_part
from furniplan.grasps import (
    CupSpots,
    GraspCandidate,
    ToolCheck,
    explain_no_grasp,
    exposed_faces,
    face_region,
    grasp_candidates,
    widest_disc_m,
)
from furniplan.models import make_model
from furniplan.sequence import AdjacencyGraph

SHARED_DATA = Path(__file__).resolve().parents[3] / "shared" / "data"
CUP_M = 0.05
TOOL_M = 0.12
CUP50 = ToolCheck(CUP_M, TOOL_M)  # the cup these tests were written for


def assembly_of(name: str, meshes_m: dict[str, trimesh.Trimesh]) -> Assembly:
    """An Assembly of world-frame meshes in metres, parts built by the loader's builder."""
    parts = tuple(
        build_part(n, f"{name}/{n}.stl", meshes_m[n], Tolerances()) for n in sorted(meshes_m)
    )
    return Assembly(name, name, parts, np.eye(4), "m")


def model_assembly(model: str, **options: float) -> Assembly:
    meshes = {n: m.copy().apply_scale(1e-3) for n, m in make_model(model, **options).items()}
    return assembly_of(model, meshes)


def slab(lo, hi) -> trimesh.Trimesh:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return trimesh.creation.box(extents=hi - lo).apply_translation((lo + hi) / 2)


def disc_points(c: GraspCandidate, radius: float, rings: int = 6, per_ring: int = 36):
    """(n, 3) points filling the cup disc, part frame: centre plus concentric rings."""
    T = c.grasp.T_part_tcp
    pts = [T[:3, 3]]
    for r in np.linspace(radius / rings, radius, rings):
        a = np.linspace(0.0, 2 * np.pi, per_ring, endpoint=False)
        pts.append(T[:3, 3] + r * (np.outer(np.cos(a), T[:3, 0]) + np.outer(np.sin(a), T[:3, 1])))
    return np.vstack([np.atleast_2d(p) for p in pts])


def assert_disc_on_face(part: Part, c: GraspCandidate, radius: float) -> None:
    """The whole disc lies on the part's surface, in the face's plane and outline."""
    face = part.planar_faces[c.grasp.face_index]
    pts = disc_points(c, radius)
    _, dist, tri = trimesh.proximity.closest_point(part.mesh, pts)
    assert dist.max() < 1e-6, "disc leaves the surface (edge or hole)"
    assert np.all(part.mesh.face_normals[tri] @ face.normal > 0.999)
    assert np.abs((pts - face.centroid) @ face.normal).max() < 1e-6
    u = face.outline[1] - face.outline[0]
    u /= np.linalg.norm(u)
    v = np.cross(face.normal, u)
    to2 = lambda p: np.stack([(p - face.centroid) @ u, (p - face.centroid) @ v], axis=1)  # noqa: E731
    assert Polygon2D(to2(face.outline)).contains_points(to2(pts)).all()


def assert_tool_free(part: Part, assembly: Assembly, c: GraspCandidate, radius: float) -> None:
    """Points filling the tool cylinder are above the floor and outside every other part."""
    T_world_tcp = part.T_world_part @ c.grasp.T_part_tcp
    out = -T_world_tcp[:3, 2]
    base = disc_points(c, radius * 0.999, rings=3, per_ring=16) @ part.T_world_part[:3, :3].T
    base += part.T_world_part[:3, 3]
    heights = np.linspace(0.0005, TOOL_M, 25)
    cyl = (base[None] + heights[:, None, None] * out).reshape(-1, 3)
    assert cyl[:, 2].min() > 0.0, "tool goes below the floor"
    for other in assembly.parts:
        if other.name != part.name:
            inside = other.world_mesh.contains(cyl)
            assert not inside.any(), f"tool of {part.name} enters {other.name}"


@pytest.fixture(scope="module")
def box() -> Assembly:
    return model_assembly("box")


def test_box_candidates_lie_on_exposed_faces_with_free_tool(box: Assembly) -> None:
    for part in box.parts:
        cands = grasp_candidates(part, box, CUP50)
        assert cands, part.name
        exposed = exposed_faces(part, box)
        for c in cands:
            T = c.grasp.T_part_tcp
            assert np.allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-9)
            assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
            assert np.allclose(T[:3, 3], c.point)
            face = part.planar_faces[c.grasp.face_index]
            assert np.allclose(T[:3, 2], -face.normal, atol=1e-9), "tool z = inward normal"
            assert c.grasp.face_index in exposed
            assert_disc_on_face(part, c, CUP_M / 2)
            assert_tool_free(part, box, c, CUP_M / 2)


def test_ranked_best_first_and_best_is_near_centroid(box: Assembly) -> None:
    top = box.part("top")
    cands = grasp_candidates(top, box, CUP50)
    scores = [c.score for c in cands]
    assert scores == sorted(scores, reverse=True)
    best = cands[0]
    # The top's outer (upward) face, at the projection of the centroid (the part origin).
    assert top.planar_faces[best.grasp.face_index].normal[2] > 0.99
    assert np.linalg.norm(best.point[:2]) < CUP_M / 2


def test_spins_are_distinct_turns_about_the_normal(box: Assembly) -> None:
    cands = grasp_candidates(box.part("front"), box, CUP50, spots=CupSpots(spins=6))
    first = [c for c in cands if np.allclose(c.point, cands[0].point)]
    assert len(first) == 6
    xs = np.array([c.grasp.T_part_tcp[:3, 0] for c in first])
    angles = np.degrees(
        np.arctan2(np.cross(xs[0], xs) @ first[0].grasp.T_part_tcp[:3, 2], xs @ xs[0])
    )
    assert np.allclose(np.sort(np.mod(angles, 360.0)), np.arange(0.0, 360.0, 60.0), atol=1e-6)


def test_same_seed_same_candidates(box: Assembly) -> None:
    a = grasp_candidates(box.part("left"), box, CUP50, seed=3)
    b = grasp_candidates(box.part("left"), box, CUP50, seed=3)
    assert [c.score for c in a] == [c.score for c in b]
    assert all(
        np.array_equal(x.grasp.T_part_tcp, y.grasp.T_part_tcp) for x, y in zip(a, b, strict=True)
    )


def test_floor_face_and_face_under_a_neighbour_are_never_candidates() -> None:
    # A wide base slab on the floor, a smaller block standing on its middle, and a
    # large plate lying on top of the block covering it completely.
    asm = assembly_of(
        "stack",
        {
            "base": slab((-0.3, -0.2, 0.0), (0.3, 0.2, 0.02)),
            "block": slab((-0.1, -0.1, 0.02), (0.1, 0.1, 0.12)),
            "plate": slab((-0.1, -0.1, 0.12), (0.1, 0.1, 0.14)),
        },
    )
    base, block, plate = asm.part("base"), asm.part("block"), asm.part("plate")
    down = [i for i, f in enumerate(base.planar_faces) if f.normal[2] < -0.99]
    up = [i for i, f in enumerate(base.planar_faces) if f.normal[2] > 0.99]
    assert down[0] not in exposed_faces(base, asm)
    cands = grasp_candidates(base, asm, CUP50)
    assert cands and all(c.grasp.face_index == up[0] for c in cands)
    for c in cands:
        # Beside the block: the disc keeps out of its footprint by the cup radius.
        x, y = np.abs(c.point[:2] + base.centroid[:2])
        assert x >= 0.1 + CUP_M / 2 or y >= 0.1 + CUP_M / 2
        assert_tool_free(base, asm, c, CUP_M / 2)
    # The block's top face is under the plate, its bottom on the base: neither is a candidate.
    covered = {i for i, f in enumerate(block.planar_faces) if abs(f.normal[2]) > 0.99}
    assert not covered & {c.grasp.face_index for c in grasp_candidates(block, asm, CUP50)}
    assert not covered & set(exposed_faces(block, asm))
    assert {
        plate.planar_faces[c.grasp.face_index].normal[2]
        for c in grasp_candidates(plate, asm, CUP50)
    } == {1.0}


def test_part_hovering_within_tool_length_covers_a_face() -> None:
    def top_face_candidates(gap: float) -> int:
        asm = assembly_of(
            "hover",
            {
                "panel": slab((-0.2, -0.2, 0.0), (0.2, 0.2, 0.02)),
                "shelf": slab((-0.3, -0.3, 0.02 + gap), (0.3, 0.3, 0.04 + gap)),
                "post": slab((0.3, -0.02, 0.0), (0.34, 0.02, 0.04 + gap)),
            },
        )
        panel = asm.part("panel")
        return len(grasp_candidates(panel, asm, CUP50))

    assert top_face_candidates(0.06) == 0  # 60 mm above: the 120 mm tool does not fit
    assert top_face_candidates(0.2) > 0


def test_disc_avoids_holes_in_the_face() -> None:
    panel = slab((-0.2, -0.15, 0.0), (0.2, 0.15, 0.02))
    # One large hole where the best grasp would be (at the centroid), and two rows of small ones.
    holes = [trimesh.creation.cylinder(radius=0.01, height=0.1)]
    holes += [
        trimesh.creation.cylinder(radius=0.004, height=0.1).apply_translation((x, y, 0.0))
        for x in np.arange(-0.15, 0.16, 0.05)
        for y in (-0.06, 0.06)
    ]
    drilled = trimesh.boolean.difference([panel, *holes], engine="manifold")
    asm = assembly_of("drilled", {"panel": drilled})
    part = asm.part("panel")
    cands = grasp_candidates(part, asm, CUP50)
    assert cands
    for c in cands:
        assert_disc_on_face(part, c, CUP_M / 2)


def test_cup_may_span_a_t_junction_inside_one_flat_region() -> None:
    # Subdividing one of the two top triangles leaves T-junctions along the diagonal:
    # one flat region split into two planar faces that share no mesh edge.
    plate = trimesh.creation.box(extents=(0.3, 0.1, 0.02)).apply_translation((0, 0, 0.01))
    top = np.flatnonzero(plate.face_normals[:, 2] > 0.99)
    plate = plate.subdivide(face_index=top[:1])
    asm = assembly_of("tjunction", {"plate": plate})
    part = asm.part("plate")
    on_top = [c for c in grasp_candidates(part, asm, CUP50) if c.grasp.T_part_tcp[2, 2] < -0.99]
    assert on_top
    # The diagonal runs through the centre: a disc centred within 20 mm of it reaches
    # across the diagonal (its radius is 25 mm) onto the other face.
    assert min(np.linalg.norm(c.point[:2]) for c in on_top) < 0.02
    for c in on_top:
        _, dist, _ = trimesh.proximity.closest_point(part.mesh, disc_points(c, CUP_M / 2))
        assert dist.max() < 1e-6


def test_tiny_part_says_why_it_has_no_grasp() -> None:
    asm = assembly_of(
        "dowel",
        {
            "panel": slab((-0.2, -0.2, 0.0), (0.2, 0.2, 0.018)),
            "dowel_3": slab((-0.015, -0.004, 0.018), (0.015, 0.004, 0.026)),
        },
    )
    dowel = asm.part("dowel_3")
    assert grasp_candidates(dowel, asm, CUP50) == ()
    why = explain_no_grasp(dowel, asm, CUP50)
    assert "'dowel_3'" in why
    assert "8 × 30 mm is too narrow for the 50 mm suction cup, which needs a 56 mm" in why
    assert explain_no_grasp(asm.part("panel"), asm, CUP50) == ""


def test_a_wide_ring_too_thin_for_the_cup_says_how_wide_a_disc_fits() -> None:
    # A 190 mm ring plate with a 130 mm bore: its face is 190 mm across, but no disc
    # wider than the 30 mm ring fits on it, and the refusal says so.
    ring = trimesh.creation.annulus(r_min=0.065, r_max=0.095, height=0.01, sections=64)
    asm = assembly_of("ring", {"ring": ring.apply_translation((0, 0, 0.005))})
    part = asm.part("ring")
    assert grasp_candidates(part, asm, CUP50) == ()
    why = explain_no_grasp(part, asm, CUP50)
    assert "190 × 190 mm is too narrow for the 50 mm suction cup" in why
    widest = int(re.search(r"the widest on it is (\d+) mm", why).group(1))
    assert 28 <= widest <= 30
    top = max(range(len(part.planar_faces)), key=lambda i: part.planar_faces[i].area_m2)
    assert widest_disc_m(face_region(part, top, 0.0)) == pytest.approx(0.03, abs=0.002)


def test_covered_part_names_what_covers_it() -> None:
    asm = assembly_of(
        "sandwich",
        {
            "lower": slab((-0.2, -0.2, 0.0), (0.2, 0.2, 0.02)),
            "filling": slab((-0.2, -0.2, 0.02), (0.2, 0.2, 0.04)),
            "upper": slab((-0.2, -0.2, 0.04), (0.2, 0.2, 0.06)),
        },
    )
    filling = asm.part("filling")
    assert grasp_candidates(filling, asm, CUP50) == ()
    graph = AdjacencyGraph(asm.names, [("filling", "lower"), ("filling", "upper")])
    why = explain_no_grasp(filling, asm, CUP50, contacts=graph)
    assert "'filling'" in why and "covered" in why
    assert "'lower'" in why and "'upper'" in why


def test_face_buried_inside_another_part_is_covered() -> None:
    # Modelling error: a plate lies wholly inside a big block; the tool would be too.
    asm = assembly_of(
        "buried",
        {
            "block": slab((-0.2, -0.2, 0.0), (0.2, 0.2, 0.4)),
            "plate": slab((-0.08, -0.08, 0.19), (0.08, 0.08, 0.21)),
        },
    )
    plate = asm.part("plate")
    assert grasp_candidates(plate, asm, CUP50) == ()
    assert "'block'" in explain_no_grasp(plate, asm, CUP50)


def test_only_present_parts_are_obstacles() -> None:
    asm = assembly_of(
        "two",
        {
            "lower": slab((-0.2, -0.2, 0.0), (0.2, 0.2, 0.02)),
            "upper": slab((-0.2, -0.2, 0.02), (0.2, 0.2, 0.04)),
        },
    )
    lower = asm.part("lower")
    assert grasp_candidates(lower, asm, CUP50) == ()
    alone = grasp_candidates(lower, asm, CUP50, present=())
    assert alone and all(lower.planar_faces[c.grasp.face_index].normal[2] > 0.99 for c in alone)


def test_part_overhanging_its_own_face_blocks_the_tool_there() -> None:
    # A C-shaped bracket: a foot, a wall at its right end and a roof reaching back over it.
    foot = slab((-0.2, -0.1, 0.0), (0.2, 0.1, 0.02))
    wall = slab((0.17, -0.1, 0.02), (0.2, 0.1, 0.1))
    roof = slab((-0.05, -0.1, 0.08), (0.2, 0.1, 0.1))
    bracket = trimesh.boolean.union([foot, wall, roof], engine="manifold")
    asm = assembly_of("bracket", {"bracket": bracket})
    part = asm.part("bracket")
    on_foot = [
        c
        for c in grasp_candidates(part, asm, CUP50)
        if (part.T_world_part @ c.grasp.T_part_tcp)[2, 3] < 0.05
        and part.planar_faces[c.grasp.face_index].normal[2] > 0.99
    ]
    assert on_foot
    for c in on_foot:
        assert (part.T_world_part @ c.grasp.T_part_tcp)[0, 3] <= -0.05 - CUP_M / 2
    why = explain_no_grasp(part, asm, CUP50)
    assert why == ""


def test_table_legs_narrower_than_the_cup_are_explained() -> None:
    table = model_assembly("table")
    for part in table.parts:
        cands = grasp_candidates(part, table, CUP50)
        why = explain_no_grasp(part, table, CUP50)
        widths = [
            min(np.ptp(f.outline, axis=0)[np.ptp(f.outline, axis=0) > 1e-9])
            for f in part.planar_faces
        ]
        if max(widths) < CUP_M:
            assert cands == () and f"'{part.name}'" in why and "suction cup" in why
        else:
            assert (cands == ()) == (why != "")
        for c in cands:
            assert_disc_on_face(part, c, CUP_M / 2)
            assert_tool_free(part, table, c, CUP_M / 2)


def test_real_ikea_box_every_part_has_a_grasp_on_its_surface() -> None:
    folder = SHARED_DATA / "ikea-dev" / "box_lekman_0858"
    if not folder.is_dir():
        pytest.skip(f"{folder} is absent")
    asm = load_assembly(folder, units="m")
    for part in asm.parts:
        cands = grasp_candidates(part, asm, CUP50)
        assert cands, explain_no_grasp(part, asm, CUP50)
        for c in cands[::4]:
            face = part.planar_faces[c.grasp.face_index]
            assert np.allclose(c.grasp.T_part_tcp[:3, 2], -face.normal, atol=1e-9)
            _, dist, _ = trimesh.proximity.closest_point(part.mesh, disc_points(c, CUP_M / 2))
            assert dist.max() < 1e-4


def test_a_sliver_triangle_does_not_widen_the_disc() -> None:
    # A triangle of no area (three points on a line, as meshes carry) holds no point
    # of the face: the ring's widest disc stays the ring's width.
    ring = trimesh.creation.annulus(r_min=0.065, r_max=0.095, height=0.01, sections=64)
    asm = assembly_of("ring", {"ring": ring.apply_translation((0, 0, 0.005))})
    part = asm.part("ring")
    top = max(range(len(part.planar_faces)), key=lambda i: part.planar_faces[i].area_m2)
    region = face_region(part, top, 0.0)
    sliver = np.array([[[-0.09, 0.0], [0.0, 0.0], [0.09, 0.0]]])
    with_sliver = dataclasses.replace(region, triangles=np.concatenate([region.triangles, sliver]))
    assert widest_disc_m(with_sliver) == widest_disc_m(region) == pytest.approx(0.03, abs=0.002)
