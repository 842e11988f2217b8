"""Staging poses: on the floor, grasp face up, stable, beside and within reach of the arm."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh
from matplotlib.path import Path as Polygon2D
from scipy.spatial import ConvexHull, cKDTree

from furniplan.config import Tolerances
from furniplan.errors import BlueprintError, ConfigError, NoPlanPossible
from furniplan.geometry import Assembly, build_part
from furniplan.grasps import CupSpots, Grasp, grasp_candidates
from furniplan.models import make_model
from furniplan.robot import ArmKinematics, arm_model
from furniplan.sequence import DisassemblyPlan, RemovalPath, SequenceStats
from furniplan.staging import (
    OVERHANG_INSET_M,
    StagingFloor,
    StagingLimits,
    load_staging,
    resting_rotation,
    rotation_between,
    save_staging,
    stage_parts,
    staging_height_problem,
    support_of,
)

TOOL_M = 0.12
CLEARANCE_M = 0.05


def base_pose(x: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = [x, 0.0, 0.25]
    return T


BASES = {"A": base_pose(0.5), "B": base_pose(-0.5)}
TOOL = np.eye(4)
TOOL[2, 3] = TOOL_M
KINEMATICS = {arm: ArmKinematics(arm_model("ur5"), T, TOOL) for arm, T in BASES.items()}


def assembly_of(name: str, meshes_m: dict[str, trimesh.Trimesh]) -> Assembly:
    parts = tuple(
        build_part(n, f"{name}/{n}.stl", meshes_m[n], Tolerances()) for n in sorted(meshes_m)
    )
    return Assembly(name, name, parts, np.eye(4), "m")


def model_assembly(model: str) -> Assembly:
    meshes = {n: m.copy().apply_scale(1e-3) for n, m in make_model(model).items()}
    return assembly_of(model, meshes)


def best_grasps(asm: Assembly) -> dict[str, Grasp]:
    out = {}
    for part in asm.parts:
        cands = grasp_candidates(part, asm)
        if cands:
            out[part.name] = cands[0].grasp
    return out


def footprint(asm: Assembly, name: str, T: np.ndarray) -> np.ndarray:
    pts = (asm.part(name).mesh.vertices @ T[:3, :3].T + T[:3, 3])[:, :2]
    return pts[ConvexHull(pts).vertices]


def polygon_gap(p: np.ndarray, q: np.ndarray) -> float:
    """Distance between two convex polygons by dense boundary sampling; 0 if they meet."""
    if Polygon2D(q).contains_points(p).any() or Polygon2D(p).contains_points(q).any():
        return 0.0

    def boundary(poly: np.ndarray) -> np.ndarray:
        a, b = poly, np.roll(poly, -1, axis=0)
        t = np.linspace(0.0, 1.0, 400)[:, None, None]
        return (a + t * (b - a)).reshape(-1, 2)

    d, _ = cKDTree(boundary(q)).query(boundary(p))
    return float(d.min())


def farthest_grasps(asm: Assembly) -> dict[str, Grasp]:
    """Per part, the candidate grasp farthest from the part's centroid (a long lever)."""
    out = {}
    for part in asm.parts:
        cands = grasp_candidates(part, asm, spots=CupSpots(64, spins=3))
        if cands:
            out[part.name] = max(cands, key=lambda c: np.linalg.norm(c.point)).grasp
    return out


def plank_beside_box() -> tuple[Assembly, dict[str, Grasp]]:
    """A small box assembly plus a 0.9 m plank lying beside it: too long to stage unturned."""
    meshes = {n: m.copy().apply_scale(1e-3) for n, m in make_model("box").items()}
    meshes["plank"] = trimesh.creation.box(extents=(0.9, 0.1, 0.02)).apply_translation(
        (0.0, 0.4, 0.01)
    )
    asm = assembly_of("plank", meshes)
    return asm, best_grasps(asm)


@pytest.fixture(scope="module", params=["box", "table", "bookshelf", "box-far", "plank"])
def staged(request):
    if request.param == "plank":
        asm, grasps = plank_beside_box()
    elif request.param.endswith("-far"):
        asm = model_assembly(request.param.removesuffix("-far"))
        grasps = farthest_grasps(asm)
    else:
        asm = model_assembly(request.param)
        grasps = best_grasps(asm)
    order = [n for n in asm.names if n in grasps]
    arms = {n: "AB"[i % 2] for i, n in enumerate(order)}
    if request.param == "plank":
        arms["plank"] = "A"
    poses = stage_parts(asm, order, arms, grasps, StagingFloor(BASES, clearance_m=CLEARANCE_M))
    return asm, grasps, arms, poses


def test_every_part_is_staged(staged) -> None:
    asm, grasps, arms, poses = staged
    assert set(poses) == set(arms) and len(poses) >= 4


def test_staged_parts_lie_on_the_floor_grasp_face_up_and_stable(staged) -> None:
    asm, grasps, arms, poses = staged
    for name, T in poses.items():
        part = asm.part(name)
        R = T[:3, :3]
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0
        world = part.mesh.vertices @ R.T + T[:3, 3]
        assert abs(world[:, 2].min()) < 1e-9, "rests on z = 0"
        T_world_tcp = T @ grasps[name].T_part_tcp
        assert np.allclose(T_world_tcp[:3, 2], [0, 0, -1], atol=1e-9), "tool points down"
        normal = R @ part.planar_faces[grasps[name].face_index].normal
        assert np.allclose(normal, [0, 0, 1], atol=1e-9), "grasp face up"
        # Stable: the centre of mass is well inside the support polygon on the floor.
        support = world[world[:, 2] < 1e-6, :2]
        hull = support[ConvexHull(support).vertices]
        com = T[:2, 3]
        assert Polygon2D(hull).contains_point(com)
        a, b = hull, np.roll(hull, -1, axis=0)
        d, r = b - a, com - a
        edge_dist = np.abs(d[:, 0] * r[:, 1] - d[:, 1] * r[:, 0]) / np.linalg.norm(d, axis=1)
        assert edge_dist.min() >= 0.005


def test_staged_parts_are_outside_the_assembly_area_and_apart(staged) -> None:
    asm, grasps, arms, poses = staged
    pts = np.vstack([p.world_mesh.vertices[:, :2] for p in asm.parts])
    area = pts[ConvexHull(pts).vertices]
    prints = {n: footprint(asm, n, T) for n, T in poses.items()}
    for name, fp in prints.items():
        assert polygon_gap(fp, area) >= CLEARANCE_M - 1e-3, name
        for arm, T_base in BASES.items():
            # Clear of every arm's base (pedestal): a tiny polygon around the base axis.
            axis = T_base[:2, 3] + 1e-6 * np.array([[1, 0], [0, 1], [-1, -1]])
            assert polygon_gap(fp, axis) >= StagingLimits().base_keepout_m - 1e-3, (name, arm)
    names = sorted(prints)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            assert polygon_gap(prints[a], prints[b]) >= CLEARANCE_M - 1e-3, (a, b)


def test_staged_parts_are_within_reach_of_their_arm(staged) -> None:
    asm, grasps, arms, poses = staged
    for name, T in poses.items():
        T_world_tcp = T @ grasps[name].T_part_tcp
        flange = T_world_tcp[:3, 3] + TOOL_M * np.array([0, 0, 1.0])
        shoulder = BASES[arms[name]][:3, 3] + [0, 0, arm_model("ur5").d1]
        assert np.linalg.norm(flange - shoulder) <= 0.85
        # Real inverse kinematics of the assigned arm reaches the grasp...
        assert KINEMATICS[arms[name]].ik(T_world_tcp), name
        # ...and the part lies on that arm's side of the assembly.
        assert np.sign(T_world_tcp[0, 3]) == np.sign(BASES[arms[name]][0, 3])


def test_footprints_keep_off_the_arm_bases() -> None:
    # Wanting spots close to the base, the 0.9 m plank would lie across the pedestal.
    asm, grasps = plank_beside_box()
    near = StagingLimits(preferred_radius_m=0.2)
    poses = stage_parts(asm, ["plank"], {"plank": "A"}, grasps, StagingFloor(BASES, limits=near))
    fp = footprint(asm, "plank", poses["plank"])
    for T_base in BASES.values():
        axis = T_base[:2, 3] + 1e-6 * np.array([[1, 0], [0, 1], [-1, -1]])
        assert polygon_gap(fp, axis) >= near.base_keepout_m - 1e-3


def test_reach_predicate_is_consulted_and_its_refusal_reported() -> None:
    asm = model_assembly("box")
    grasps = best_grasps(asm)
    calls = []

    def ik_reach(arm: str, T_world_tcp: np.ndarray, grasp: object) -> bool:
        calls.append(arm)
        return bool(KINEMATICS[arm].ik(T_world_tcp))

    order = list(grasps)
    arms = dict.fromkeys(order, "B")
    poses = stage_parts(asm, order, arms, grasps, StagingFloor(BASES, reachable=ik_reach))
    assert len(calls) >= len(order) and set(calls) == {"B"}
    assert all(p[0, 3] < 0 for p in poses.values())
    with pytest.raises(NoPlanPossible, match=r"for arm 'A'.*refused by the reach test") as err:
        stage_parts(
            asm,
            order[:1],
            {order[0]: "A"},
            grasps,
            StagingFloor(BASES, reachable=lambda arm, T, g: False),
        )
    assert (err.value.part, err.value.arm) == (order[0], "A")


def test_no_room_within_reach_names_the_part_and_numbers() -> None:
    asm = model_assembly("box")
    grasps = best_grasps(asm)
    order = list(grasps)
    arms = dict.fromkeys(order, "A")
    with pytest.raises(NoPlanPossible) as err:
        stage_parts(asm, order, arms, grasps, StagingFloor(BASES, clearance_m=0.6))
    msg = str(err.value)
    assert "cannot stage part" in msg and "for arm 'A'" in msg
    assert "0.60 m from the assembly footprint" in msg and "the assembly area" in msg
    short = StagingLimits(reach_m=0.3)
    with pytest.raises(NoPlanPossible, match="out of reach"):
        stage_parts(asm, order[:1], arms, grasps, StagingFloor(BASES, limits=short))


def test_a_grasp_face_without_a_flat_face_opposite_lies_on_a_flat_side_the_cup_tilted() -> None:
    # A wedge: lying with its sloping face up it would rest on an edge; it lies on a
    # flat side instead, the cup coming down square to the slope.
    profile = np.array([[0.0, 0.0], [0.3, 0.0], [0.0, 0.2]]) - [0.1, 0.07]
    corners = np.vstack([np.c_[profile, np.zeros(3)], np.c_[profile, np.full(3, 0.1)]])
    wedge = trimesh.convex.convex_hull(corners)
    asm = assembly_of("wedge", {"wedge": wedge})
    part = asm.part("wedge")
    sloped = [
        c.grasp
        for c in grasp_candidates(part, asm)
        if min(-c.grasp.T_part_tcp[:2, 2]) > 0.3  # outward normal along +x and +y
    ]
    assert sloped
    R = resting_rotation(part, sloped[0])
    assert support_of(part, R) >= 0.005
    tilt = np.degrees(np.arccos(-(R @ sloped[0].T_part_tcp[:3, 2])[2]))
    assert 1.0 < tilt <= 60.0
    staged = stage_parts(asm, ["wedge"], {"wedge": "A"}, {"wedge": sloped[0]}, StagingFloor(BASES))
    assert np.allclose(staged["wedge"][:3, :3] @ [0, 0, 1], R @ [0, 0, 1], atol=1e-9)


def test_a_part_standing_with_its_centre_of_mass_beyond_its_foot_lies_tilted() -> None:
    # A Γ bracket: a long arm on a short post at one end. Grasped on the arm's top and
    # pointed straight down, it would stand on the post's foot with most of its mass
    # hanging beside it; it lies on the foot's edge and the arm's far end instead.
    post = trimesh.creation.box(extents=(0.06, 0.1, 0.1)).apply_translation((0.17, 0, 0.05))
    arm = trimesh.creation.box(extents=(0.4, 0.1, 0.02)).apply_translation((0.0, 0, 0.11))
    bracket = trimesh.boolean.union([post, arm], engine="manifold")
    asm = assembly_of("gamma", {"gamma": bracket})
    part = asm.part("gamma")
    top = [c.grasp for c in grasp_candidates(part, asm) if c.grasp.T_part_tcp[2, 2] < -0.99]
    assert top
    straight = rotation_between(top[0].T_part_tcp[:3, 2], np.array([0.0, 0.0, -1.0]))
    assert support_of(part, straight) < 0  # the straight-down rest: beyond the foot
    R = resting_rotation(part, top[0])
    assert support_of(part, R) >= 0.005
    tilt = np.degrees(np.arccos(-(R @ top[0].T_part_tcp[:3, 2])[2]))
    assert tilt == pytest.approx(np.degrees(np.arctan2(0.1, 0.34)), abs=1.0)


def test_finishing_paths_are_kept_clear() -> None:
    asm = model_assembly("box")
    grasps = best_grasps(asm)
    moving = "right"
    order = [n for n in grasps if n != moving]
    arms = dict.fromkeys(order, "A")
    # The right panel leaves low along +x, straight over arm A's best staging spots.
    home = asm.part(moving).T_world_part
    poses = np.repeat(home[None], 13, axis=0)
    poses[:, 0, 3] += np.linspace(0.0, 1.2, 13)
    path = RemovalPath(moving, poses, "line", np.array([1.0, 0, 0]), tuple(order))
    plan = DisassemblyPlan(
        (moving, *order), (path,), "default", "connected", np.eye(4), SequenceStats()
    )
    swept = [footprint(asm, moving, T) for T in poses[1:]]

    def worst_gap(staged: dict[str, np.ndarray]) -> float:
        return min(polygon_gap(footprint(asm, n, T), s) for n, T in staged.items() for s in swept)

    free = stage_parts(asm, order, arms, grasps, StagingFloor(BASES))
    assert worst_gap(free) < CLEARANCE_M  # without the plan, a part lies on the path
    kept = stage_parts(asm, order, arms, grasps, StagingFloor(BASES), plan)
    assert worst_gap(kept) >= CLEARANCE_M - 1e-3


def test_inconsistent_inputs_are_config_errors() -> None:
    asm = model_assembly("box")
    grasps = best_grasps(asm)
    with pytest.raises(ConfigError, match="no part named 'lid'.*bottom"):
        stage_parts(asm, ["lid"], {"lid": "A"}, grasps, StagingFloor(BASES))
    with pytest.raises(ConfigError, match="'top' has no arm"):
        stage_parts(asm, ["top"], {}, grasps, StagingFloor(BASES))
    with pytest.raises(ConfigError, match="arm 'C'; the arms are: A, B"):
        stage_parts(asm, ["top"], {"top": "C"}, grasps, StagingFloor(BASES))
    with pytest.raises(ConfigError, match="'top' has no grasp"):
        stage_parts(asm, ["top"], {"top": "A"}, {}, StagingFloor(BASES))


# --- the staging file ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def box_staged():
    asm = model_assembly("box")
    grasps = best_grasps(asm)
    order = list(asm.names)
    arms = {n: "AB"[i % 2] for i, n in enumerate(order)}
    return asm, stage_parts(asm, order, arms, grasps, StagingFloor(BASES))


def test_staging_file_round_trips(tmp_path: Path, box_staged) -> None:
    asm, poses = box_staged
    path = tmp_path / "staging.json"
    save_staging(path, poses)
    loaded = load_staging(path, asm)
    assert set(loaded) == set(poses)
    for name in poses:
        assert np.allclose(loaded[name], poses[name], atol=1e-12)
    # The matrix form reads the same.
    matrix = {n: {"T_world_part": T.tolist()} for n, T in poses.items()}
    path.write_text(json.dumps(matrix))
    assert all(np.allclose(load_staging(path, asm)[n], poses[n]) for n in poses)


def write(tmp_path: Path, data) -> Path:
    path = tmp_path / "bad_staging.json"
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def entries(poses) -> dict:
    return {n: {"T_world_part": T.tolist()} for n, T in poses.items()}


@pytest.mark.parametrize(
    ("change", "pattern"),
    [
        (lambda d: d.update(lid=d["top"]), r"unknown part 'lid'; the parts are: back, bottom"),
        (lambda d: d.pop("top"), r"no pose for part 'top'"),
        (
            lambda d: d.update(top={"position": [0, "x", 0], "quaternion_wxyz": [1, 0, 0, 0]}),
            r"part 'top'.*\"position\" must hold 3 numbers",
        ),
        (
            lambda d: d.update(top={"position": [0, 0], "quaternion_wxyz": [1, 0, 0, 0]}),
            r"part 'top'.*\"position\" must hold 3 numbers, got shape 2",
        ),
        (
            lambda d: d.update(top={"position": [2, 0, 1], "quaternion_wxyz": [2, 0, 0, 0]}),
            r"part 'top'.*length 2, not 1",
        ),
        (
            lambda d: d.update(top={"position": [2, 0, 1]}),
            r"part 'top'.*missing 'quaternion_wxyz'",
        ),
        (
            lambda d: d.update(top={"T_world_part": (2 * np.eye(4)).tolist()}),
            r"part 'top'.*last row",
        ),
        (
            lambda d: d.update(top={"T_world_part": np.diag([1.0, 1, -1, 1]).tolist()}),
            r"part 'top'.*not a rotation",
        ),
        (
            lambda d: d.update(top={"position": [2, 0, 0], "quaternion_wxyz": [1, 0, 0, 0]}),
            r"part 'top'.*9\.0 mm below the floor",
        ),
        (lambda d: d.update(top=[1, 2, 3]), r"part 'top': expected an object"),
    ],
)
def test_bad_staging_files_are_rejected_clearly(tmp_path, box_staged, change, pattern) -> None:
    asm, poses = box_staged
    data = entries(poses)
    change(data)
    path = write(tmp_path, data)
    with pytest.raises(BlueprintError, match=pattern) as err:
        load_staging(path, asm)
    assert str(path) in str(err.value)


def test_unreadable_staging_files(tmp_path, box_staged) -> None:
    asm, _ = box_staged
    with pytest.raises(BlueprintError, match=r"no such file"):
        load_staging(tmp_path / "absent.json", asm)
    with pytest.raises(BlueprintError, match=r"not valid JSON \(line 1"):
        load_staging(write(tmp_path, "{oops"), asm)
    with pytest.raises(BlueprintError, match=r"expected a JSON object.*got list"):
        load_staging(write(tmp_path, "[]"), asm)
    with pytest.raises(BlueprintError, match=r"non-finite"):
        load_staging(
            write(tmp_path, '{"top": {"position": [NaN, 0, 0], "quaternion_wxyz": [1, 0, 0, 0]}}'),
            asm,
            required=["top"],
        )


def test_a_part_staged_too_high_for_the_arm_is_named_before_any_spot_is_tried() -> None:
    # A 1.2 m post held on its top face would stand upright, its grasp point 1.2 m up
    # (25 cm square, so that it stands: tilted 12° before it falls).
    post = trimesh.creation.box((0.25, 0.25, 1.2))
    post.apply_translation((0.0, 0.0, 0.6))
    asm = assembly_of("post", {"post": post})
    top = next(
        c.grasp
        for c in grasp_candidates(asm.parts[0], asm)
        if c.grasp.T_part_tcp[2, 2] < -0.99  # tool pointing down onto the top face
    )
    problem = staging_height_problem(asm.parts[0], top, BASES["A"], StagingLimits())
    assert problem is not None and "1.20 m above the floor, out of reach" in problem
    side = next(
        c.grasp for c in grasp_candidates(asm.parts[0], asm) if abs(c.grasp.T_part_tcp[2, 2]) < 0.01
    )
    assert staging_height_problem(asm.parts[0], side, BASES["A"], StagingLimits()) is None


def test_footprints_lie_in_the_staging_regions_and_clear_of_obstacles() -> None:
    """A cell's staging regions bound where parts wait; its obstacles push them away."""
    asm = model_assembly("box")
    grasps = best_grasps(asm)
    order = [n for n in asm.names if n in grasps]
    arms = {n: "AB"[i % 2] for i, n in enumerate(order)}
    regions = ((0.25, -0.8, 1.2, 0.0), (-1.2, 0.0, -0.25, 0.8))  # A's front right, B's back left
    poses = stage_parts(asm, order, arms, grasps, StagingFloor(BASES, regions=regions))
    for name, T in poses.items():
        fp = footprint(asm, name, T)
        assert any(
            np.all(fp.min(axis=0) >= r[:2]) and np.all(fp.max(axis=0) <= r[2:]) for r in regions
        ), name
    # An obstacle where the first part lay pushes it elsewhere, clear of it.
    first = order[0]
    lo, hi = (
        footprint(asm, first, poses[first]).min(axis=0),
        footprint(asm, first, poses[first]).max(axis=0),
    )
    block = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    moved = stage_parts(
        asm,
        order[:1],
        arms,
        grasps,
        StagingFloor(BASES, regions=regions, fixed=(("block", block),)),
    )
    assert polygon_gap(footprint(asm, first, moved[first]), block) >= 0.05 - 1e-6


@pytest.mark.parametrize("off_rad", [0.0, 1e-9, 1e-6, 1e-3, 0.5])
def test_the_turn_that_lays_a_face_down_is_a_rotation_even_nearly_upside_down(
    off_rad: float,
) -> None:
    # A face pointing up to within a micro-radian is common in CAD meshes; the IK
    # solver rejects every pose whose rotation is off by more than rounding.
    up = np.array([np.sin(off_rad), 0.0, np.cos(off_rad)])
    down = np.array([0.0, 0.0, -1.0])
    R = rotation_between(up, down)
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(R @ up, down, atol=1e-12)


NARROW_TABLE = (-1.2, -0.4, 1.2, 0.4)


def test_a_part_too_big_for_the_table_top_overhangs_its_edge_centre_of_mass_inside() -> None:
    """On a table with no staging regions, a panel that fits nowhere wholly on the top
    may overhang its edge, its centre of mass and grasp point kept inside it."""
    asm = model_assembly("box")
    grasps = best_grasps(asm)
    order = [n for n in asm.names if n in grasps]
    arms = {n: "AB"[i % 2] for i, n in enumerate(order)}
    with pytest.raises(NoPlanPossible, match="no free floor spot"):
        stage_parts(asm, order, arms, grasps, StagingFloor(BASES, regions=(NARROW_TABLE,)))
    poses = stage_parts(asm, order, arms, grasps, StagingFloor(BASES, table=NARROW_TABLE))
    lo, hi = np.array(NARROW_TABLE[:2]), np.array(NARROW_TABLE[2:])
    inset = OVERHANG_INSET_M - 1e-9
    overhanging = []
    for name, T in poses.items():
        fp = footprint(asm, name, T)
        grasp_xy = (T @ grasps[name].T_part_tcp)[:2, 3]
        for point in (T[:2, 3], grasp_xy):  # the centre of mass (the part frame's origin)
            assert np.all(point >= lo + inset) and np.all(point <= hi - inset), name
        if np.any(fp.min(axis=0) < lo) or np.any(fp.max(axis=0) > hi):
            overhanging.append(name)
    assert overhanging
    # Where a part fits wholly on the top, it lies there: a wide table stages as a
    # staging region of the same size does.
    wide = (-1.2, -0.6, 1.2, 0.6)
    on_top = stage_parts(asm, order, arms, grasps, StagingFloor(BASES, table=wide))
    as_region = stage_parts(asm, order, arms, grasps, StagingFloor(BASES, regions=(wide,)))
    assert on_top.keys() == as_region.keys()
    for name in on_top:
        np.testing.assert_array_equal(on_top[name], as_region[name])
