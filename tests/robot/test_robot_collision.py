"""The arm collision model, the workcell and the motion displacement bound."""

from __future__ import annotations

import coal
import numpy as np
import pytest
import trimesh

from furniplan.geometry import bvh
from furniplan.robot import (
    HOME_Q,
    PEDESTAL,
    ArmCollisionModel,
    LinkShape,
    default_workcell,
    reach_check,
)

DOWN = np.diag([1.0, -1.0, -1.0])  # TCP z axis pointing at the floor


def _at(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


def _tcp_pose(point: tuple[float, float, float], R: np.ndarray = DOWN) -> np.ndarray:
    T = _at(*point)
    T[:3, :3] = R
    return T


@pytest.fixture(scope="module")
def cell():
    return default_workcell("ur5")


@pytest.fixture()
def arms(cell):
    return cell.collision_model("A"), cell.collision_model("B")


def _reach(cell, name: str, point, R=DOWN) -> np.ndarray:
    q = cell.kinematics(name).ik_closest(_tcp_pose(point, R), HOME_Q)
    assert q is not None, f"arm {name} cannot reach {point}"
    return q


# A panel like a shelf board, 400 x 300 x 18 mm, frame at its centre.
PANEL = trimesh.creation.box((0.4, 0.3, 0.018))


def test_default_workcell_layout(cell) -> None:
    assert cell.arm_names == ("A", "B")
    np.testing.assert_allclose(cell.mount("A").T_world_base[:3, 3], [0.5, 0.0, 0.25])
    np.testing.assert_allclose(cell.mount("B").T_world_base[:3, 3], [-0.5, 0.0, 0.25])
    for name in cell.arm_names:
        T = cell.mount(name).T_world_base
        towards = -T[:3, 0]  # the zero-angle reach direction
        to_origin = -T[:3, 3] / np.linalg.norm(T[:3, 3])
        assert towards @ np.array([*to_origin[:2], 0.0]) / np.linalg.norm(to_origin[:2]) > 0.999
        np.testing.assert_allclose(T[:3, 2], [0, 0, 1])
    moved = default_workcell("ur10e", bases={"L": (0.0, 0.8, 0.3), "R": (0.0, -0.8, 0.3)})
    assert moved.arm_names == ("L", "R") and moved.arm.name == "ur10e"


def test_home_is_collision_free(cell, arms) -> None:
    a, b = arms
    for arm, other in ((a, b), (b, a)):
        assert not arm.self_collides(HOME_Q)
        assert not arm.hits_floor(HOME_Q)
        assert not arm.hits_arm(HOME_Q, other, HOME_Q)
        assert not arm.in_collision(HOME_Q, other=other, q_other=HOME_Q)
        assert arm.colliding_pairs(HOME_Q, other=other, q_other=HOME_Q) == []
        assert arm.clearance(HOME_Q, other=other, q_other=HOME_Q) > 0.05


def test_folded_elbow_self_collides(arms) -> None:
    a, _ = arms
    folded = np.array([0.0, -np.pi / 2, 3.0, 0.0, np.pi / 2, 0.0])
    assert a.kinematics.model.within_limits(folded)
    assert a.self_collides(folded)
    pairs = a.colliding_pairs(folded)
    assert ("shoulder_joint", "forearm_tube") in pairs
    assert not a.self_collides(folded * [1, 1, 0.5, 1, 1, 1])


def test_arm_hitting_its_own_pedestal_self_collides(arms) -> None:
    a, _ = arms
    # Tool level, pointing back at its own base axis, below the base plate.
    towards_base = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    base = a.kinematics.T_world_base[:3, 3]
    touching = _tcp_pose((base[0] - 0.09, base[1], 0.15), towards_base)
    q = a.kinematics.ik_closest(touching, HOME_Q)
    assert q is not None
    assert a.self_collides(q)
    assert a.colliding_pairs(q) == [("tool_cup", "pedestal")]
    # Clear of the pedestal (radius 0.1 m) the same branch is free.
    assert a.shapes[-1].radius_m == pytest.approx(0.1)
    clear = _tcp_pose((base[0] - 0.13, base[1], 0.15), towards_base)
    q_clear = a.kinematics.ik_closest(clear, q, same_branch=True)
    assert q_clear is not None and not a.self_collides(q_clear)


def test_two_arms_reaching_the_same_point_collide(cell, arms) -> None:
    a, b = arms
    qa = _reach(cell, "A", (0.0, 0.0, 0.3))
    qb = _reach(cell, "B", (0.0, 0.0, 0.3))
    assert not a.self_collides(qa) and not b.self_collides(qb)
    assert a.hits_arm(qa, b, qb) and b.hits_arm(qb, a, qa)
    assert a.in_collision(qa, other=b, q_other=qb)
    assert a.clearance(qa, other=b, q_other=qb, floor=False) <= 0.0
    # Side by side, 0.4 m apart, they are clear.
    qa = _reach(cell, "A", (0.2, 0.0, 0.3))
    qb = _reach(cell, "B", (-0.2, 0.0, 0.3))
    assert not a.hits_arm(qa, b, qb)
    assert a.clearance(qa, other=b, q_other=qb, floor=False) > 0.1


def test_other_arms_pedestal_is_an_obstacle() -> None:
    cell = default_workcell("ur5", bases={"A": (0.35, 0.0, 0.25), "B": (-0.35, 0.0, 0.25)})
    a, b = cell.collision_model("A"), cell.collision_model("B")
    qb = _reach(cell, "B", (0.28, 0.0, 0.1))
    assert not b.self_collides(qb) and not b.hits_floor(qb)
    assert b.hits_arm(qb, a, HOME_Q)
    assert ("tool_cup", "A:pedestal") in b.colliding_pairs(qb, other=a, q_other=HOME_Q)
    # For parts: the pedestal and base housing come as coal obstacles.
    fixed = a.fixed_obstacles()
    assert len(fixed) == 2
    box = bvh(trimesh.creation.box((0.05, 0.05, 0.05)))
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    inside = coal.Transform3s(np.eye(3), np.array([0.35, 0.0, 0.1]))
    hits = [
        coal.collide(g, coal.Transform3s(T[:3, :3], T[:3, 3]), box, inside, req, res)
        for g, T in fixed
    ]
    assert any(hits)


def test_arm_reaching_into_the_floor_collides(cell, arms) -> None:
    a, _ = arms
    above = _reach(cell, "A", (0.1, 0.0, 0.002))
    below = _reach(cell, "A", (0.1, 0.0, -0.005))
    assert not a.hits_floor(above)
    assert a.hits_floor(below)
    assert a.colliding_pairs(below) == [("tool_cup", "floor")]
    assert a.clearance(above) == pytest.approx(0.002, abs=1e-9)
    margin = cell.collision_model("A", margin_m=0.005)
    assert margin.hits_floor(above)


def test_floor_test_agrees_with_coal_halfspace(arms) -> None:
    a, _ = arms
    floor = coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
    identity = coal.Transform3s()
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    rng = np.random.default_rng(4)
    model = a.kinematics.model
    seen = set()
    for q in rng.uniform(model.lower_rad, model.upper_rad, (300, 6)):
        T = a.pose(q)
        hit = False
        for k, shape in enumerate(a.shapes):
            if shape.link <= 0:
                continue
            res.clear()
            tf = coal.Transform3s(T[k, :3, :3], T[k, :3, 3])
            hit |= bool(coal.collide(shape.geometry(), tf, floor, identity, req, res))
        assert a.hits_floor(q) == hit
        seen.add(hit)
    assert seen == {True, False}


def test_meshes_and_the_part_under_the_cup(cell, arms) -> None:
    a, _ = arms
    q = _reach(cell, "A", (0.1, 0.0, 0.3))
    panel = bvh(PANEL)
    # The held panel's top face 0.5 mm into the cup.
    held = (panel, _at(0.1, 0.0, 0.3 - 0.009 + 0.0005))
    assert a.hits_meshes(q, [held])
    assert not a.hits_meshes(q, [held], exclude_tool_contact=True)
    assert not a.in_collision(q, carried=[held])
    assert a.in_collision(q, meshes=[held])
    # The exclusion is for the cup only: a panel cutting the wrist still collides.
    through_wrist = (panel, _at(0.1, 0.0, 0.3 + 0.2))
    assert a.hits_meshes(q, [through_wrist], exclude_tool_contact=True)
    # 5 cm below the cup: clear, and the clearance says 5 cm.
    below = (panel, _at(0.1, 0.0, 0.3 - 0.05 - 0.009))
    assert not a.hits_meshes(q, [below])
    assert a.clearance(q, meshes=[below], floor=False) == pytest.approx(0.05, abs=1e-6)
    assert a.clearance(q, meshes=[below]) == pytest.approx(0.05, abs=1e-6)
    with_margin = cell.collision_model("A", margin_m=0.06)
    assert with_margin.hits_meshes(q, [below])


def test_prefilters_lose_no_collision(cell, arms) -> None:
    """Bounding-sphere culling must agree with testing every pair."""
    a, b = arms
    rng = np.random.default_rng(5)
    model = a.kinematics.model
    panels = [(bvh(PANEL), _at(*rng.uniform([-0.3, -0.3, 0.0], [0.3, 0.3, 0.6]))) for _ in range(6)]
    outcomes = {"self": set(), "arm": set(), "mesh": set()}
    for q in rng.uniform(model.lower_rad, model.upper_rad, (150, 6)):
        # B mirrors A (both face the origin), so they often meet.
        qb = np.clip(q + rng.normal(0.0, 0.3, 6), model.lower_rad, model.upper_rad)
        pairs = a.colliding_pairs(q, meshes=panels, other=b, q_other=qb)
        names = {s.name for s in a.shapes}
        self_pairs = [p for p in pairs if p[1] in names]
        arm_pairs = [p for p in pairs if p[1].startswith("B:")]
        mesh_pairs = [p for p in pairs if p[1].startswith("mesh")]
        assert a.self_collides(q) == bool(self_pairs)
        assert a.hits_arm(q, b, qb) == bool(arm_pairs)
        assert a.hits_meshes(q, panels) == bool(mesh_pairs)
        outcomes["self"].add(bool(self_pairs))
        outcomes["arm"].add(bool(arm_pairs))
        outcomes["mesh"].add(bool(mesh_pairs))
    assert all(v == {True, False} for v in outcomes.values()), outcomes


def test_clearance_equals_the_smallest_pair_distance(cell, arms) -> None:
    a, _ = arms
    rng = np.random.default_rng(8)
    panels = [(bvh(PANEL), _at(*rng.uniform([-0.3, -0.3, 0.0], [0.3, 0.3, 0.6]))) for _ in range(4)]
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    checked = 0
    for _ in range(40):
        target = _tcp_pose(tuple(rng.uniform([-0.3, -0.3, 0.2], [0.3, 0.3, 0.7])))
        q = a.kinematics.ik_closest(target, HOME_Q)
        if q is None or a.hits_meshes(q, panels):
            continue
        T = a.pose(q)
        brute = np.inf
        for k, shape in enumerate(a.shapes):
            if shape.link <= 0:
                continue
            tf = coal.Transform3s(T[k, :3, :3], T[k, :3, 3])
            for geom, T_mesh in panels:
                res.clear()
                d = coal.distance(
                    shape.geometry(),
                    tf,
                    geom,
                    coal.Transform3s(T_mesh[:3, :3], T_mesh[:3, 3]),
                    req,
                    res,
                )
                brute = min(brute, d)
        assert a.clearance(q, meshes=panels, floor=False) == pytest.approx(brute, abs=1e-9)
        checked += 1
    assert checked >= 10


def test_arm_versus_arm_is_symmetric(arms) -> None:
    a, b = arms
    rng = np.random.default_rng(6)
    model = a.kinematics.model
    for _ in range(100):
        qa = rng.uniform(model.lower_rad, model.upper_rad)
        qb = rng.uniform(model.lower_rad, model.upper_rad)
        assert a.hits_arm(qa, b, qb) == b.hits_arm(qb, a, qa)


def test_counters(cell) -> None:
    a = cell.collision_model("A")
    assert a.checks == 0 and a.pair_tests == 0
    a.in_collision(HOME_Q, meshes=[(bvh(PANEL), _at(0.0, 0.0, 0.009))])
    assert a.checks >= 3 and a.pair_tests >= 1
    a.reset_counters()
    assert a.checks == 0


def _surface_points(shape: LinkShape, rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 3) points on a shape's surface, in its own frame."""
    phi = rng.uniform(0, 2 * np.pi, n)
    z = rng.uniform(-shape.half_length_m, shape.half_length_m, n)
    pts = np.column_stack([shape.radius_m * np.cos(phi), shape.radius_m * np.sin(phi), z])
    if shape.kind == "capsule":
        cap = rng.normal(size=(n // 4, 3))
        cap *= shape.radius_m / np.linalg.norm(cap, axis=1, keepdims=True)
        cap[:, 2] += np.sign(cap[:, 2]) * shape.half_length_m
        pts = np.vstack([pts, cap])
    else:
        r = shape.radius_m * np.sqrt(rng.uniform(0, 1, n // 4))
        ends = np.column_stack([r * np.cos(phi[: n // 4]), r * np.sin(phi[: n // 4])])
        z_end = np.where(rng.uniform(size=n // 4) < 0.5, -1, 1) * shape.half_length_m
        pts = np.vstack([pts, np.column_stack([ends, z_end])])
    return pts


def test_displacement_bound_bounds_every_link_point(cell) -> None:
    a = cell.collision_model("A")
    rng = np.random.default_rng(7)
    moving = [(k, s) for k, s in enumerate(a.shapes) if s.link > 0]
    local = {k: _surface_points(s, rng, 80) for k, s in moving}
    model = a.kinematics.model
    extra = 0.3  # a carried part reaching 0.3 m from the TCP
    carried = rng.normal(size=(50, 3))
    carried *= extra / np.linalg.norm(carried, axis=1, keepdims=True)
    ratios = []
    for _ in range(25):
        qa = rng.uniform(model.lower_rad / 2, model.upper_rad / 2)
        qb = qa + rng.uniform(-0.6, 0.6, 6)
        path = np.linspace(qa, qb, 120)
        travelled = np.zeros(1)
        previous = None
        for q in path:
            T = a.pose(q)
            tcp = a.kinematics.tcp(q)
            pts = np.vstack(
                [local[k] @ T[k, :3, :3].T + T[k, :3, 3] for k, _ in moving]
                + [carried @ tcp[:3, :3].T + tcp[:3, 3]]
            )
            if previous is not None:
                travelled = travelled + np.linalg.norm(pts - previous, axis=1)
            previous = pts
        arm_only = travelled[: -len(carried)].max()
        bound_arm = a.max_displacement(qa, qb)
        assert arm_only <= bound_arm
        assert travelled.max() <= a.max_displacement(qa, qb, extra_radius_m=extra)
        ratios.append(arm_only / bound_arm)
    assert max(ratios) > 0.3, ratios  # a bound, but not a vacuous one
    n = a.substeps(np.zeros(6), np.full(6, 0.1), 0.005)
    assert n == int(np.ceil(a.max_displacement(np.zeros(6), np.full(6, 0.1)) / 0.005))


def test_reach_check(cell) -> None:
    names, dist = reach_check(cell, (0.0, 0.0, 0.1))
    assert names == ("A", "B")
    shoulder_a = np.array([0.5, 0.0, 0.25 + cell.arm.d1])
    assert dist["A"] == pytest.approx(np.linalg.norm(shoulder_a - [0.0, 0.0, 0.1]))
    names, _ = reach_check(cell, (1.2, 0.0, 0.3))
    assert names == ("A",)
    names, _ = reach_check(cell, (0.0, 3.0, 0.0))
    assert names == ()
    # With an orientation, IK decides.
    names, _ = reach_check(cell, (0.0, 0.0, 0.1), R_world_tcp=DOWN)
    assert names == ("A", "B")
    names, _ = reach_check(cell, (0.5, 0.0, 1.5), R_world_tcp=DOWN)
    assert names == ()


def test_pedestal_link_index(arms) -> None:
    a, _ = arms
    ped = [s for s in a.shapes if s.link == PEDESTAL]
    assert len(ped) == 1
    assert ped[0].half_length_m == pytest.approx(0.125)
    assert isinstance(a, ArmCollisionModel)
