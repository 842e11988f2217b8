"""Unit tests of the disassembly planner's pieces (furniplan.sequence).

Goals (Alg. 2), contact rules, the searches on hand-made blocking tables, the
OMPL wrapper, orientation, and small real-mesh assemblies end to end.
"""

from __future__ import annotations

import dataclasses
from dataclasses import replace

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from furniplan.config import PlanConfig, Tolerances
from furniplan.errors import BudgetExhausted, ConfigError, NoPlanPossible
from furniplan.geometry import Assembly, CollisionWorld, build_part
from furniplan.motion import RrtQuery, RrtSettings, rrt_connect, seed_for
from furniplan.sequence import (
    AdjacencyGraph,
    DefaultProblem,
    Exclusions,
    Move,
    MoveLibrary,
    SequenceMemo,
    StaticMoves,
    candidate_directions,
    clearing_distance,
    components,
    cut_parts,
    format_no_plan,
    goal_direction,
    iddfs,
    in_plane,
    memo_search,
    paper_goal,
    plan_disassembly,
    resting_poses,
    rule_violation,
)

TOL = Tolerances()


# ----------------------------------------------------------------------------- helpers


def box_part(name: str, lo, hi):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    mesh = trimesh.creation.box(extents=hi - lo)
    mesh.apply_translation((lo + hi) / 2)
    return build_part(name, f"{name}.stl", mesh, TOL)


def assembly_of(*parts) -> Assembly:
    return Assembly(
        name="test",
        source="memory",
        parts=tuple(sorted(parts, key=lambda p: p.name)),
        T_world_cad=np.eye(4),
        units="m",
    )


def move(part: str, blockers=(), kind: str = "line") -> Move:
    return Move(
        part, kind, f"{kind} of {part}", np.array([0, 0, 1.0]), np.eye(4)[None], frozenset(blockers)
    )


def table_problem(table, pairs, rule="connected", on_floor=None):
    names = tuple(sorted(table))
    moves = StaticMoves({p: [move(p, b) for b in table[p]] for p in names})
    return DefaultProblem(names, moves, AdjacencyGraph(names, pairs), rule, on_floor=on_floor)


def stack3() -> Assembly:
    """Three 0.2 m cubes stacked: a on the floor, b on a, c on b."""
    return assembly_of(
        box_part("a", [-0.1, -0.1, 0.0], [0.1, 0.1, 0.2]),
        box_part("b", [-0.1, -0.1, 0.2], [0.1, 0.1, 0.4]),
        box_part("c", [-0.1, -0.1, 0.4], [0.1, 0.1, 0.6]),
    )


def chain_contacts(asm: Assembly) -> AdjacencyGraph:
    return AdjacencyGraph(asm.names, [("a", "b"), ("b", "c")])


# ----------------------------------------------------------------------------- goals


def test_goal_points_away_from_the_assembly_centroid_at_the_given_distance():
    goal = paper_goal(np.array([1.0, 0.0, 2.0]), np.array([0.0, 0.0, 2.0]), 3.0)
    np.testing.assert_allclose(goal, [4.0, 0.0, 2.0])


def test_goal_below_the_floor_is_mirrored():
    # direction (0, 0, -1), distance 2 from z = 0.5: z = -1.5 becomes 1.5
    goal = paper_goal(np.array([0.3, 0.0, 0.5]), np.array([0.3, 0.0, 1.0]), 2.0)
    np.testing.assert_allclose(goal, [0.3, 0.0, 1.5])


def test_goal_of_a_part_at_the_assembly_centroid_is_straight_up():
    c = np.array([0.2, -0.1, 0.4])
    np.testing.assert_allclose(goal_direction(c, c), [0, 0, 1])
    np.testing.assert_allclose(paper_goal(c, c.copy(), 1.5), c + [0, 0, 1.5])


def test_goal_uses_the_volume_weighted_centroid_of_all_parts():
    big = box_part("big", [-0.5, -0.5, 0.0], [0.5, 0.5, 0.1])  # volume 0.1
    small = box_part("small", [0.4, -0.05, 0.1], [0.5, 0.05, 0.2])  # volume 0.001
    asm = assembly_of(big, small)
    expected = (0.1 * big.centroid + 0.001 * small.centroid) / 0.101
    np.testing.assert_allclose(asm.volume_centroid(), expected)
    from furniplan.sequence import assembly_goal

    d = small.centroid - expected
    want = small.centroid + d / np.linalg.norm(d) * asm.largest_dimension_m
    np.testing.assert_allclose(assembly_goal(asm, "small"), want)


def test_clearing_distance_separates_points_from_the_box():
    rng = np.random.default_rng(3)
    bounds = np.array([[-1.0, -0.5, 0.0], [1.0, 0.5, 0.8]])
    pts = rng.uniform(bounds[0], bounds[1], size=(50, 3))
    for _ in range(20):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        moved = pts + d * clearing_distance(pts, bounds, d, 0.01)
        corners = np.array(
            [[x, y, z] for x in bounds[:, 0] for y in bounds[:, 1] for z in bounds[:, 2]]
        )
        assert (moved @ d).min() >= (corners @ d).max() + 0.01 - 1e-12


def test_candidate_directions_are_unit_and_distinct():
    dirs = candidate_directions(
        np.array([0.0, 0.6, -0.8]), np.eye(3), [("n", np.array([0.0, 0.0, 1.0]))]
    )
    v = np.array([d for _, d in dirs])
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0)
    gram = v @ v.T - np.eye(len(v))
    assert gram.max() < 1.0 - 1e-6
    labels = [label for label, _ in dirs]
    assert "away from the centroid, mirrored up" in labels
    # in-plane directions of a z normal are horizontal
    for _, t in in_plane(dirs, np.array([0.0, 0.0, 1.0])):
        assert abs(t[2]) < 1e-12


# ----------------------------------------------------------------------------- rules


def test_paper_rule_needs_every_remaining_part_to_touch_another():
    g = AdjacencyGraph("abcd", [("a", "b"), ("b", "c"), ("c", "d")])
    assert rule_violation("paper", frozenset("acd"), "b", g) == (
        "removing b would leave a touching no other part"
    )
    assert rule_violation("paper", frozenset("abcd") - {"d"}, "d", g) is None
    # two or fewer parts left: ignored
    assert rule_violation("paper", frozenset("ac"), "b", g) is None


def test_connected_rule_names_the_pieces():
    g = AdjacencyGraph("abcde", [("a", "b"), ("c", "d"), ("b", "e"), ("d", "e")])
    msg = rule_violation("connected", frozenset("abcd"), "e", g)
    assert msg == "removing e would split the rest into {a, b} | {c, d}"
    assert rule_violation("connected", frozenset("abe"), "c", g) is None
    # the paper rule accepts the same split (everyone still touches someone)
    assert rule_violation("paper", frozenset("abcd"), "e", g) is None
    assert components(frozenset("abcd"), g) == [frozenset("ab"), frozenset("cd")]


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(1, 9),
    edges=st.lists(st.tuples(st.integers(0, 8), st.integers(0, 8)), max_size=20),
)
def test_cut_parts_agree_with_splitting_by_components(n, edges):
    names = [f"p{i}" for i in range(n)]
    pairs = [(names[a], names[b]) for a, b in edges if a < n and b < n and a != b]
    g = AdjacencyGraph(names, pairs)
    everyone = frozenset(names)
    cuts = cut_parts(everyone, g)
    if len(components(everyone, g)) > 1:
        assert cuts is None
        return
    assert cuts is not None
    for p in names:
        splits = len(components(everyone - {p}, g)) > 1
        assert (p in cuts) == splits, (p, pairs)


def test_floor_rule_checks_the_last_part():
    g = AdjacencyGraph("ab", [("a", "b")])
    on_floor = {"a": True, "b": False}.__getitem__
    assert rule_violation("connected", frozenset("a"), "b", g, on_floor) is None
    assert "does not rest on the floor" in rule_violation(
        "connected", frozenset("b"), "a", g, on_floor
    )


def test_unknown_rule_is_a_config_error_listing_the_rules():
    with pytest.raises(ConfigError, match="connected, paper"):
        rule_violation("glued", frozenset("a"), "b", AdjacencyGraph("ab", []))


# ----------------------------------------------------------------------------- searches


def test_memo_search_on_a_stack_takes_it_apart_top_down():
    table = {"a": [{"b"}], "b": [{"c"}], "c": [set()]}
    problem = table_problem(table, [("a", "b"), ("b", "c")], on_floor=lambda n: n == "a")
    result = memo_search(problem)
    assert [p for p, _ in result.steps] == ["c", "b", "a"]


def test_memo_search_respects_the_floor_rule():
    # b could go last geometrically, but only a rests on the floor
    table = {"a": [set()], "b": [set()]}
    problem = table_problem(table, [("a", "b")], on_floor=lambda n: n == "a")
    assert [p for p, _ in memo_search(problem).steps] == ["b", "a"]


def test_connected_rule_keeps_every_stage_connected():
    names = "abcde"
    pairs = [("a", "b"), ("b", "c"), ("c", "d"), ("d", "e")]
    table = {n: [set()] for n in names}
    problem = table_problem(table, pairs)
    order = [p for p, _ in memo_search(problem).steps]
    g = AdjacencyGraph(names, pairs)
    left = set(names)
    for p in order:
        left.discard(p)
        assert len(components(frozenset(left), g)) <= 1


def test_impossible_table_names_the_deepest_state_and_its_blockers():
    # x and y lock each other; four free parts around them
    free = ["p1", "p2", "p3", "p4"]
    table = {n: [set()] for n in free}
    table["x"] = [{"y"}, {"y", "p1"}]
    table["y"] = [{"x"}]
    pairs = [(f, "x") for f in free] + [("x", "y")]
    problem = table_problem(table, pairs, rule="paper")
    with pytest.raises(NoPlanPossible) as info:
        memo_search(problem)
    err = info.value
    assert "none of x, y can be removed" in err.reason
    assert err.details == (
        "x: cannot leave (blocked by y): blocked along every straight direction: "
        "line of x by y; line of x by y",
        "y: cannot leave (blocked by x): blocked along every straight direction: line of y by x",
    )
    text = format_no_plan(err)
    assert text.startswith("No Plan Possible: ") and "x: cannot leave (blocked by y)" in text


def test_memoisation_expands_each_set_at_most_once():
    free = ["p1", "p2", "p3", "p4"]
    table = {n: [set()] for n in free}
    table["x"] = [{"y"}]
    table["y"] = [{"x"}]
    pairs = [(f, "x") for f in free] + [("x", "y")]
    nodes = {}
    for name, search in (("memo", memo_search), ("iddfs", iddfs)):
        counter = CountingProblem(table_problem(table, pairs, rule="paper"))
        with pytest.raises(NoPlanPossible):
            search(counter)
        assert max(counter.visits.values()) == 1 or name == "iddfs"
        nodes[name] = len(counter.visits), sum(counter.visits.values())
    assert nodes["memo"][0] == nodes["memo"][1] == 2**4  # every subset of the free parts
    assert nodes["iddfs"][1] > nodes["memo"][1]  # the paper's search repeats sets


class CountingProblem:
    """Wraps a problem and counts how often each state is expanded (``order`` is called)."""

    def __init__(self, inner):
        self.inner = inner
        self.parts = inner.parts
        self.tiers = inner.tiers
        self.visits: dict[frozenset[str], int] = {}

    def violation(self, remaining, removed):
        return self.inner.violation(remaining, removed)

    def order(self, state):
        self.visits[state] = self.visits.get(state, 0) + 1
        return self.inner.order(state)

    def move(self, part, state, tier):
        return self.inner.move(part, state, tier)

    def why_stuck(self, part, state):
        return self.inner.why_stuck(part, state)

    def proof(self, part, state):
        return self.inner.proof(part, state)

    def sampling(self):
        return self.inner.sampling()

    def interlock(self, state):
        return self.inner.interlock(state)


class SampledProblem(CountingProblem):
    """A table problem whose part ``x`` moves only by a sampled path that was not found:
    its cuts are not proven (as an RRT-Connect query out of checks)."""

    def proof(self, part, state):
        return None if part == "x" else self.inner.proof(part, state)

    def sampling(self):
        return "2 RRT-Connect queries, each of at most 50 validity checks"


@pytest.mark.parametrize("search", [memo_search, iddfs])
def test_a_cut_without_proof_ends_in_budget_exhausted_saying_what_was_tried(search):
    free = ["p1", "p2"]
    table = {n: [set()] for n in free}
    table["x"] = [{"y"}]
    table["y"] = [{"x"}]
    pairs = [(f, "x") for f in free] + [("x", "y")]
    with pytest.raises(BudgetExhausted) as info:
        search(SampledProblem(table_problem(table, pairs, rule="paper")))
    err = info.value
    assert not isinstance(err, NoPlanPossible)
    text = str(err)
    assert "not proven impossible" in text and "x with y present" in text, text
    assert "2 RRT-Connect queries, each of at most 50 validity checks" in text
    assert "states of the search expanded" in text and "for 4 of 4 parts" in text
    assert "y: cannot leave (blocked by x)" in text  # the deepest state, as a proof would
    assert err.phase == "planning the sequence" and "RRT-Connect" in err.tried


def test_order_tries_fewest_blockers_first():
    table = {"a": [{"b", "c"}], "b": [{"c"}], "c": [set()]}
    problem = table_problem(table, [("a", "b"), ("b", "c"), ("a", "c")])
    assert problem.order(frozenset("abc")) == ["c", "b", "a"]


# ----------------------------------------------------------------------------- OMPL wrapper

BOUNDS = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]])


def at(x, y=0.0, z=0.0):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def outside_cube(T) -> bool:
    return not (np.abs(T[:3, 3]) < 0.3).all()


@pytest.mark.parametrize("space", ["R3", "SE3"])
def test_rrt_goes_around_an_obstacle(space):
    res = rrt_connect(
        outside_cube,
        RrtQuery(at(-0.6), at(0.6), BOUNDS),
        RrtSettings(0.01, space=space, radius_m=0.05, seed=7),
    )
    assert res.found and res.status == "Exact solution"
    np.testing.assert_allclose(res.q[0], at(-0.6))
    np.testing.assert_allclose(res.q[-1][:3, 3], [0.6, 0, 0])
    # every pose, and the straight joins between them sampled finely, avoid the cube
    for T0, T1 in zip(res.q[:-1], res.q[1:], strict=True):
        for s in np.linspace(0, 1, 200):
            assert outside_cube(at(*((1 - s) * T0[:3, 3] + s * T1[:3, 3])))
    if space == "R3":
        np.testing.assert_allclose(res.q[:, :3, :3], np.broadcast_to(np.eye(3), (len(res.q), 3, 3)))


def test_rrt_fails_inside_a_closed_box():
    def in_cavity_or_outside(T) -> bool:  # walls between |p| = 0.4 and 0.5
        m = np.abs(T[:3, 3]).max()
        return m < 0.4 or m > 0.5

    res = rrt_connect(
        in_cavity_or_outside,
        RrtQuery(at(0.0), at(0.8), BOUNDS),
        RrtSettings(0.01, space="SE3", time_s=0.3, seed=3),
    )
    assert not res.found and res.q is None


def test_rrt_same_seed_same_path():
    query = RrtQuery(at(-0.6), at(0.6, 0.1), BOUNDS)
    settings = RrtSettings(0.01, space="SE3", radius_m=0.05, seed=11)
    a = rrt_connect(outside_cube, query, settings)
    rrt_connect(outside_cube, query, replace(settings, seed=12))  # in between
    b = rrt_connect(outside_cube, query, settings)
    assert a.found and b.found
    np.testing.assert_array_equal(a.q, b.q)


def test_seed_for_is_stable_and_non_zero():
    assert seed_for(0, "a", "b") == seed_for(0, "a", "b")
    assert seed_for(0, "a", "b") != seed_for(1, "a", "b")
    assert all(seed_for(s, "x") > 0 for s in range(100))


# ----------------------------------------------------------------------------- real meshes


def test_stack_plans_top_down_with_straight_lines():
    asm = stack3()
    world = CollisionWorld(asm, TOL)
    plan = plan_disassembly(
        asm, PlanConfig(), contacts=chain_contacts(asm), memo=SequenceMemo(world)
    )
    assert plan.removal_order == ("c", "b", "a")
    assert plan.assembly_order == ("a", "b", "c")
    for path in plan.paths:
        assert path.kind == "line"
        np.testing.assert_allclose(path.poses[0], asm.part(path.part).T_world_part)
        assert world.path_free(path.part, path.poses, path.obstacles) is None
    assert plan.path("c").obstacles == ("a", "b")
    np.testing.assert_allclose(plan.path("c").direction, [0, 0, 1], atol=1e-12)
    assert plan.stats.nodes_expanded == 3 and plan.stats.collision_checks > 0


def test_paper_strategy_plans_the_stack_with_translation_rrt():
    asm = stack3()
    world = CollisionWorld(asm, TOL)
    cfg = dataclasses.replace(PlanConfig(), strategy="paper", rrt_time_s=1.0)
    plan = plan_disassembly(asm, cfg, contacts=chain_contacts(asm), memo=SequenceMemo(world))
    assert plan.strategy == "paper" and plan.contact_rule == "paper"
    assert len(plan.removal_order) == 3 and plan.stats.rrt_calls >= 3
    for path in plan.paths:
        assert path.kind == "rrt"
        rot = path.poses[:, :3, :3]
        np.testing.assert_allclose(rot, np.broadcast_to(np.eye(3), rot.shape))
        assert world.path_free(path.part, path.poses, path.obstacles, floor=True) is None
    again = plan_disassembly(asm, cfg, contacts=chain_contacts(asm), memo=SequenceMemo(world))
    assert again.removal_order == plan.removal_order
    for p, q in zip(plan.paths, again.paths, strict=True):
        np.testing.assert_array_equal(p.poses, q.poses)


def shell_with_block():
    """A closed hollow cube (one part) with a block resting inside its cavity."""
    outer = trimesh.creation.box(extents=[0.4, 0.4, 0.4])
    inner = trimesh.creation.box(extents=[0.3, 0.3, 0.3])
    shell = trimesh.boolean.difference([outer, inner], engine="manifold")
    shell.apply_translation([0, 0, 0.2])
    block = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    block.apply_translation([0, 0, 0.05 + 0.05])
    return assembly_of(
        build_part("shell", "shell.stl", shell, TOL), build_part("block", "block.stl", block, TOL)
    )


def test_block_in_a_closed_shell_has_no_plan_and_says_why():
    asm = shell_with_block()
    world = CollisionWorld(asm, TOL)
    cfg = dataclasses.replace(PlanConfig(), rrt_time_s=0.2)
    contacts = AdjacencyGraph(asm.names, [("block", "shell")])
    with pytest.raises(NoPlanPossible) as info:
        plan_disassembly(asm, cfg, contacts=contacts, memo=SequenceMemo(world))
    err = info.value
    assert "no part of the full assembly" in err.reason
    block, shell = err.details
    assert block.startswith("block: cannot leave (blocked by shell)")
    assert "RRT-Connect in SE(3) found no path" in block
    # Proven, not just unfound: the shell's cavity is closed around the block.
    assert "proven: shut in: it lies in a closed cavity of shell" in block
    # without the shell, the block would be the first part placed, off the floor
    assert shell.startswith("shell: removing shell would leave block") and "floor" in shell


def test_slide_out_from_under_a_roof():
    """A block under a roof, fenced left, right and behind: it slides forward, then lifts."""
    parts = [
        box_part("base", [-0.6, -0.6, 0.0], [0.6, 0.6, 0.05]),
        box_part("block", [-0.1, -0.1, 0.05], [0.1, 0.1, 0.25]),
        box_part("roof", [-0.2, -0.2, 0.25], [0.2, 0.2, 0.3]),
        box_part("wall_left", [-0.6, -0.6, 0.05], [-0.5, 0.6, 0.4]),
        box_part("wall_right", [0.5, -0.6, 0.05], [0.6, 0.6, 0.4]),
        box_part("wall_back", [-0.5, 0.5, 0.05], [0.5, 0.6, 0.4]),
        box_part("wall_front", [-0.5, -0.6, 0.05], [0.5, -0.5, 0.4]),
    ]
    asm = assembly_of(*parts)
    world = CollisionWorld(asm, TOL)
    contacts = AdjacencyGraph(
        asm.names, [("block", "base"), ("block", "roof")],
        normals={("block", "base"): [0, 0, -1.0], ("block", "roof"): [0, 0, 1.0]},
    )  # fmt: skip
    library = MoveLibrary(asm, world, contacts, TOL)
    others = frozenset(asm.names) - {"block"}
    assert library.free_move("block", others, slides=False) is None
    found = library.free_move("block", others)
    assert found is not None and found.kind == "slide" and len(found.poses) == 3
    assert found.blockers.isdisjoint(others)
    assert world.path_free("block", found.poses, sorted(others)) is None
    assert abs(found.direction[2]) < 1e-12  # first leg in the contact plane


# ----------------------------------------------------------------------------- orientation


def test_a_turned_assembly_moves_its_poses_and_keeps_its_meshes():
    asm = assembly_of(
        box_part("top", [-0.3, -0.2, 0.4], [0.3, 0.2, 0.45]),
        box_part("leg", [-0.05, -0.05, 0.0], [0.05, 0.05, 0.4]),
    )
    R = trimesh.transformations.rotation_matrix(np.pi, [1, 0, 0])
    from furniplan.sequence import resting_transform

    T = resting_transform(asm, R[:3, :3])
    up = asm.transformed(T)
    lo, hi = up.bounds
    np.testing.assert_allclose([lo[2], (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2], 0, atol=1e-12)
    assert up.part("top").bounds[0, 2] == pytest.approx(0.0, abs=1e-12)  # upside down: top on floor
    for p in asm.parts:
        q = up.part(p.name)
        np.testing.assert_allclose(q.T_world_part, T @ p.T_world_part, atol=1e-15)
        assert q.mesh is p.mesh and q.planar_faces is p.planar_faces  # the body frame's data
        np.testing.assert_allclose(q.axes, p.axes @ T[:3, :3].T, atol=1e-15)
        moved = trimesh.transform_points(p.world_mesh.vertices, T)
        np.testing.assert_allclose(q.world_mesh.vertices, moved, atol=1e-12)
        np.testing.assert_allclose(q.bounds, q.world_mesh.bounds, atol=1e-12)
    np.testing.assert_allclose(up.T_world_cad, T @ asm.T_world_cad)
    assert asm.transformed(np.eye(4)) is asm


def test_the_bounds_of_a_part_turned_off_the_world_s_axes_are_its_vertices():
    asm = assembly_of(box_part("plank", [-0.3, -0.05, 0.0], [0.3, 0.05, 0.02]))
    turn = trimesh.transformations.rotation_matrix(np.pi / 4, [0, 0, 1])
    plank = asm.transformed(turn).part("plank")
    half = 0.3 * np.sqrt(0.5) + 0.05 * np.sqrt(0.5)  # the corners' reach along x and y
    np.testing.assert_allclose(plank.bounds[:, :2], [[-half, -half], [half, half]], atol=1e-12)


def test_resting_poses_start_as_is():
    asm = stack3()
    poses = resting_poses(asm)
    np.testing.assert_allclose(poses[0], np.eye(4), atol=1e-12)
    assert len(poses) >= 2
    for T in poses:
        np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-9)


def test_unknown_strategy_is_a_config_error():
    with pytest.raises(ConfigError, match="default, paper"):
        plan_disassembly(stack3(), dataclasses.replace(PlanConfig(), strategy="greedy"))


def tenon_table() -> Assembly:
    """A top on four legs whose tenons sink 20 mm into it: only upside down can it be built."""
    parts = [box_part("top", [-0.3, -0.2, 0.4], [0.3, 0.2, 0.45])]
    for name, x, y in (("leg_1", -0.25, -0.15), ("leg_2", 0.25, -0.15), ("leg_3", -0.25, 0.15),
                       ("leg_4", 0.25, 0.15)):  # fmt: skip
        parts.append(box_part(name, [x - 0.03, y - 0.03, 0.0], [x + 0.03, y + 0.03, 0.42]))
    return assembly_of(*parts)


def test_real_contacts_plan_the_stack():
    from furniplan.geometry import analyse_contacts

    asm = stack3()
    contacts = analyse_contacts(asm, TOL)
    plan = plan_disassembly(asm, PlanConfig(), contacts=contacts)
    assert plan.removal_order == ("c", "b", "a")


def test_auto_orientation_turns_the_tenon_table_upside_down():
    asm = tenon_table()
    cfg = dataclasses.replace(PlanConfig(), rrt_time_s=0.2, orientation="as-is")
    # As is, the legs' only way out is down through the floor, but no proof says
    # so: RRT-Connect merely found no path in its budget (exit 3, not proven).
    with pytest.raises(BudgetExhausted, match="not proven impossible"):
        plan_disassembly(asm, cfg)
    plan = plan_disassembly(asm, dataclasses.replace(cfg, orientation="auto"))
    R = plan.T_world_assembly[:3, :3]
    np.testing.assert_allclose(R @ [0, 0, 1.0], [0, 0, -1.0], atol=1e-9)  # upside down
    assert plan.assembly_order[0] == "top"
    up = asm.transformed(plan.T_world_assembly)
    world = CollisionWorld(up, TOL)
    for path in plan.paths:
        np.testing.assert_allclose(path.poses[0], up.part(path.part).T_world_part, atol=1e-12)
        assert world.path_free(path.part, path.poses, path.obstacles) is None


def test_parts_leave_just_clear_of_the_parts_still_there():
    # Removed first, c clears b and a; a, removed last, lifts just clear of its own
    # place, not over the height of the whole stack.
    asm = stack3()
    world = CollisionWorld(asm, TOL)
    plan = plan_disassembly(
        asm, PlanConfig(), contacts=chain_contacts(asm), memo=SequenceMemo(world)
    )
    rise = {p.part: float(p.poses[-1][2, 3] - p.poses[0][2, 3]) for p in plan.paths}
    assert 0.2 < rise["c"] < 0.3
    assert 0.2 < rise["a"] < 0.3, rise
    for path in plan.paths:
        assert world.path_free(path.part, path.poses, path.obstacles) is None


def test_auto_orientation_skips_the_poses_it_is_told_to():
    asm = tenon_table()
    cfg = dataclasses.replace(PlanConfig(), rrt_time_s=0.2, orientation="auto")
    first = plan_disassembly(asm, cfg)
    try:
        other = plan_disassembly(asm, cfg, exclude=Exclusions(skip_poses=(first.T_world_assembly,)))
    except (NoPlanPossible, BudgetExhausted) as err:
        assert "resting poses left" in str(err)
    else:
        assert not np.allclose(other.T_world_assembly, first.T_world_assembly)
    with pytest.raises(NoPlanPossible, match="no other resting pose to plan in"):
        plan_disassembly(asm, cfg, exclude=Exclusions(skip_poses=tuple(resting_poses(asm))))


def test_resting_poses_have_names():
    from furniplan.sequence import pose_name

    turn = np.eye(4)
    assert pose_name(turn) == "as-is"
    turn[:3, :3] = np.diag([1.0, -1.0, -1.0])
    assert pose_name(turn) == "upside down"
    turn[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]  # CAD +y turned up
    assert pose_name(turn) == "on its side (CAD +y up)"


# ----------------------------------------------------------------------------- enclosure


def test_enclosure_proves_a_block_shut_in_by_touching_panels():
    from fixtures_geometry import six_panel_box_with_block

    from furniplan.sequence import Enclosure

    asm = six_panel_box_with_block()
    proofs = Enclosure(asm, TOL.collision_m, CollisionWorld(asm, TOL).model_overlaps)
    panels = frozenset(asm.names) - {"block"}
    # Touching panels close the cavity: their union has a closed inner surface.
    text = proofs.proof("block", panels)
    assert text is not None and "closed cavity" in text
    assert proofs.proof("block", panels - {"top"}) is None  # open at the top: no proof
    unions = proofs.unions
    assert proofs.proof("block", panels - {"top", "left"}) is None  # known open: no union
    assert proofs.unions == unions
    # Without knowing which pairs overlap in the model, nothing is proven.
    assert Enclosure(asm, TOL.collision_m, None).proof("block", panels) is None


def test_enclosure_proves_nothing_through_a_gap_or_for_an_overlapping_part():
    from fixtures_geometry import assembly_from_meshes, box_between, difference

    from furniplan.sequence import Enclosure

    def boxed(gap: float, block_hi: float):
        s, t = 0.30, 0.02
        h = s / 2
        meshes = {
            "bottom": box_between((-h, -h, 0.0), (h, h, t)),
            "top": box_between((-h, -h, s - t + gap), (h, h, s + gap)),
            "walls": box_between((-h, -h, t), (h, h, s - t)),
            "block": box_between((-0.05, -0.05, t), (0.05, 0.05, block_hi)),
        }
        meshes["walls"] = difference(
            meshes["walls"], box_between((-h + t, -h + t, 0.0), (h - t, h - t, s))
        )
        return assembly_from_meshes("boxed", meshes)

    for gap, block_hi, proven in ((0.0, 0.12, True), (0.004, 0.12, False), (0.0, 0.29, False)):
        asm = boxed(gap, block_hi)  # a 4 mm gap under the top; a block into the top
        proofs = Enclosure(asm, TOL.collision_m, CollisionWorld(asm, TOL).model_overlaps)
        found = proofs.proof("block", frozenset(asm.names) - {"block"})
        assert (found is not None) == proven, (gap, block_hi, found)
