"""End-to-end tests of the disassembly planner, every plan judged by the independent checker."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from fixtures_geometry import (
    assembly_from_meshes,
    block_behind_window,
    box_between,
    box_stack,
    box_wall,
    chain_interlock,
    peg_in_u,
    sealed_in_box,
    six_panel_box_with_block,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from furniplan.blueprint import load_assembly
from furniplan.check import check_disassembly
from furniplan.config import PlanConfig, Tolerances
from furniplan.errors import BudgetExhausted, NoPlanPossible, PlanningTimeout
from furniplan.geometry import Assembly, CollisionWorld
from furniplan.models import write_model
from furniplan.sequence import (
    DisassemblyPlan,
    RemovalPath,
    SequenceStats,
    plan_disassembly,
    straight_poses,
)

DATA = Path(__file__).resolve().parents[3] / "shared" / "data"
TOL = Tolerances()
PAPER_TIMEOUT_S = 60.0


def _model(tmp_path_factory: pytest.TempPathFactory, name: str, **options) -> Assembly:
    folder = tmp_path_factory.mktemp(name)
    write_model(name, folder, overwrite=True, **options)
    return load_assembly(folder, units="mm")


def _planned(assembly: Assembly, **config) -> DisassemblyPlan:
    """Plan and insist the independent checker accepts the plan."""
    plan = plan_disassembly(assembly, PlanConfig(**config))
    errors = check_disassembly(assembly, plan, TOL)
    assert errors == [], "\n".join(errors)
    return plan


# --- hand-written plans: the checker itself must catch each kind of fault ---------------------


def _plan(
    assembly: Assembly,
    order: list[str],
    moves: list[list[tuple[float, float, float]]],
    rule: str = "connected",
) -> DisassemblyPlan:
    """A plan from straight moves: ``moves[i]`` are the offsets (metres) of part ``order[i]``."""
    paths = []
    for i, (name, offsets) in enumerate(zip(order, moves, strict=True)):
        T0 = assembly.part(name).T_world_part
        poses = [T0]
        for offset in offsets:
            T = poses[-1].copy()
            T[:3, 3] += offset
            poses.append(T)
        first = np.asarray(offsets[0], dtype=float)
        paths.append(
            RemovalPath(
                part=name,
                poses=np.array(poses),
                kind="line",
                direction=first / np.linalg.norm(first),
                obstacles=tuple(order[i + 1 :]),
            )
        )
    return DisassemblyPlan(
        removal_order=tuple(order),
        paths=tuple(paths),
        strategy="default",
        contact_rule=rule,
        T_world_assembly=np.eye(4),
        stats=SequenceStats(),
    )


UP = [(0.0, 0.0, 0.6)]
BOXED_ORDER = ["top", "block", "left", "right", "front", "back", "bottom"]


@pytest.fixture(scope="module")
def boxed() -> Assembly:
    return six_panel_box_with_block()


def test_checker_accepts_lifting_a_closed_box_apart(boxed):
    assert check_disassembly(boxed, _plan(boxed, BOXED_ORDER, [UP] * 7), TOL) == []


def test_checker_catches_a_path_through_a_panel(boxed):
    order = ["block", "top", "left", "right", "front", "back", "bottom"]
    errors = check_disassembly(boxed, _plan(boxed, order, [UP] * 7), TOL)
    assert len(errors) == 1
    assert "'block'" in errors[0] and "'top'" in errors[0] and "step 0" in errors[0]


def test_checker_catches_a_sideways_move_into_a_neighbour(boxed):
    moves = [UP] * 7
    moves[1] = [(0.6, 0.0, 0.0)]  # the block slides into the right panel
    errors = check_disassembly(boxed, _plan(boxed, BOXED_ORDER, moves), TOL)
    assert len(errors) == 1 and "'block'" in errors[0] and "'right'" in errors[0]


def test_checker_catches_a_wrong_order():
    wall = box_wall(seed=1, rows=2, bricks=2)
    order = ["r0_b0", "r0_b1", "r1_b0"]  # a bottom brick lifted through the brick above
    errors = check_disassembly(wall, _plan(wall, order, [UP] * 3), TOL)
    assert any("'r0_b0'" in e and "'r1_b0'" in e for e in errors)


def test_checker_catches_orders_that_skip_or_repeat_parts(boxed):
    order = ["top", "block", "block", "right", "front", "back", "bottom"]
    errors = check_disassembly(boxed, _plan(boxed, order, [UP] * 7), TOL)
    assert any("more than once" in e and "'block'" in e for e in errors)
    assert any("never removes" in e and "'left'" in e for e in errors)


def test_checker_catches_a_path_starting_off_pose(boxed):
    plan = _plan(boxed, BOXED_ORDER, [UP] * 7)
    poses = plan.paths[0].poses.copy()
    poses[0, :3, 3] += (0.01, 0.0, 0.0)
    paths = (RemovalPath("top", poses, "line", np.array([0, 0, 1.0]), BOXED_ORDER[1:]),)
    bad = DisassemblyPlan(
        plan.removal_order, paths + plan.paths[1:], "default", "connected", np.eye(4), plan.stats
    )
    errors = check_disassembly(boxed, bad, TOL)
    assert any("'top'" in e and "away from the part's final pose" in e for e in errors)


def _row(count: int) -> Assembly:
    """``count`` 10 cm cubes in a row along x, each touching the next."""
    return assembly_from_meshes(
        f"row{count}",
        {f"cube{i}": box_between((0.1 * i, 0, 0), (0.1 * i + 0.1, 0.1, 0.1)) for i in range(count)},
    )


def test_checker_catches_a_disconnected_stage():
    row = _row(3)
    order = ["cube1", "cube0", "cube2"]
    errors = check_disassembly(row, _plan(row, order, [UP] * 3), TOL)
    assert len(errors) == 1 and "separate groups" in errors[0] and "'cube1'" in errors[0]
    # The paper's rule ignores stages of two parts or fewer ...
    assert check_disassembly(row, _plan(row, order, [UP] * 3, rule="paper"), TOL) == []
    # ... but not a lone part among three.
    row4 = _row(4)
    order4 = ["cube2", "cube0", "cube1", "cube3"]
    errors = check_disassembly(row4, _plan(row4, order4, [UP] * 4, rule="paper"), TOL)
    assert len(errors) == 1 and "['cube3'] touch no other" in errors[0]


def test_checker_catches_the_floor_and_the_floor_rule():
    stack = assembly_from_meshes(
        "two",
        {
            "low": box_between((0, 0, 0), (0.1, 0.1, 0.1)),
            "high": box_between((0, 0, 0.1), (0.1, 0.1, 0.2)),
        },
    )
    sideways = _plan(stack, ["low", "high"], [[(0.3, 0.0, 0.0)], UP])
    errors = check_disassembly(stack, sideways, TOL)
    assert len(errors) == 1 and "floor rule" in errors[0] and "'high'" in errors[0]
    down = _plan(stack, ["high", "low"], [UP, [(0.0, 0.0, -0.3)]])
    errors = check_disassembly(stack, down, TOL)
    assert len(errors) == 1 and "below the floor" in errors[0] and "'low'" in errors[0]


def test_checker_catches_a_path_ending_inside_the_assembly(boxed):
    moves = [UP] * 7
    moves[1] = [(0.0, 0.0, 0.001)]
    errors = check_disassembly(boxed, _plan(boxed, BOXED_ORDER, moves), TOL)
    assert len(errors) == 1 and "'block'" in errors[0] and "ends inside" in errors[0]


def test_checker_accepts_a_slanted_bar_ending_beside_the_remaining_box():
    """A bar lying square to a cube's diagonal, slid off past its corner: its own bounds
    still overlap the cube's, but the bar itself is clear of them."""
    bar = box_between((-0.06, -0.005, 0.1), (0.06, 0.005, 0.11))
    bar.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 4, [0, 0, 1]))
    bar.apply_translation((0.05, 0.05, 0.0))
    pair = assembly_from_meshes("slanted", {"cube": box_between((0, 0, 0), (0.1, 0.1, 0.1)),
                                            "bar": bar})  # fmt: skip
    off = [(0.0, 0.0, 0.002), (0.09, 0.09, 0.0), (0.0, 0.0, -0.05)]
    plan = _plan(pair, ["bar", "cube"], [off, UP])
    # Ending 40 mm below the cube's top, beside its corner (x + y > 0.2 m).
    assert check_disassembly(pair, plan, TOL) == []
    inside = _plan(pair, ["bar", "cube"], [[(0.0, 0.0, 0.002), (0.03, 0.03, 0.0),
                                            (0.0, 0.0, -0.05)], UP])  # fmt: skip
    errors = check_disassembly(pair, inside, TOL)
    assert errors and "'bar'" in errors[0]


def test_checker_samples_rotation_between_poses():
    """A square peg turned a quarter turn in its slot ends congruent but sweeps the walls."""
    u = peg_in_u()
    plan = _plan(u, ["peg", "u"], [UP, UP])
    T0 = u.part("peg").T_world_part
    turned = T0.copy()
    turned[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    lifted = turned.copy()
    lifted[2, 3] += 0.6
    spin = RemovalPath("peg", np.array([T0, turned, lifted]), "rrt", np.array([0, 0, 1.0]), ("u",))
    bad = DisassemblyPlan(
        plan.removal_order, (spin, plan.paths[1]), "default", "connected", np.eye(4), plan.stats
    )
    assert check_disassembly(u, plan, TOL) == []
    errors = check_disassembly(u, bad, TOL)
    assert len(errors) == 1 and "'peg'" in errors[0] and "'u'" in errors[0]
    assert "segment 0" in errors[0]


def test_checker_allows_leaving_a_modelled_overlap_but_not_widening_it():
    """A dowel modelled 10 mm deep inside a block (no hole): pulling it out is fine."""
    dowel = assembly_from_meshes(
        "dowel",
        {
            "block": box_between((-0.05, -0.05, 0.0), (0.05, 0.05, 0.05)),
            "dowel": box_between((-0.005, -0.005, 0.04), (0.005, 0.005, 0.09)),
        },
    )
    out = _plan(dowel, ["dowel", "block"], [UP, UP])
    assert check_disassembly(dowel, out, TOL) == []
    sideways = _plan(dowel, ["dowel", "block"], [[(0.3, 0.0, 0.0)], UP])
    errors = check_disassembly(dowel, sideways, TOL)
    assert len(errors) == 1 and "'dowel'" in errors[0] and "'block'" in errors[0]


# --- the planner on the paper's furniture -----------------------------------------------------


@pytest.fixture(scope="module")
def box_model(tmp_path_factory) -> Assembly:
    return _model(tmp_path_factory, "box")


@pytest.fixture(scope="module")
def table_model(tmp_path_factory) -> Assembly:
    return _model(tmp_path_factory, "table")


@pytest.mark.parametrize("strategy", ["default", "paper"])
def test_box_plans_in_both_strategies(box_model, strategy):
    plan = _planned(box_model, strategy=strategy, timeout_s=PAPER_TIMEOUT_S)
    assert sorted(plan.removal_order) == sorted(box_model.names)


@pytest.mark.parametrize("strategy", ["default", "paper"])
def test_table_plans_in_both_strategies(table_model, strategy):
    plan = _planned(table_model, strategy=strategy, timeout_s=PAPER_TIMEOUT_S)
    assert sorted(plan.removal_order) == sorted(table_model.names)


def test_table_under_the_papers_contact_rule(table_model):
    plan = _planned(table_model, contact_rule="paper")
    assert plan.contact_rule == "paper"


def test_table_upside_down_puts_the_top_first(table_model):
    """Paper: the table is assembled top down, the top on the floor and placed first."""
    flipped = table_model
    T_flip = np.diag([1.0, -1.0, -1.0, 1.0])
    T_flip[2, 3] = flipped.bounds[1, 2]
    meshes = {p.name: p.world_mesh.apply_transform(T_flip) for p in flipped.parts}
    upside_down = assembly_from_meshes("table_upside_down", meshes)
    plan = _planned(upside_down)
    assert plan.assembly_order[0] == "top"


def test_same_seed_same_plan(table_model):
    first = plan_disassembly(table_model, PlanConfig(seed=7))
    second = plan_disassembly(table_model, PlanConfig(seed=7))
    assert first.removal_order == second.removal_order
    for a, b in zip(first.paths, second.paths, strict=True):
        assert a.kind == b.kind and np.array_equal(a.poses, b.poses)


def test_same_seed_same_paper_plan():
    u = peg_in_u()
    config = PlanConfig(strategy="paper", seed=3, timeout_s=PAPER_TIMEOUT_S)
    first, second = plan_disassembly(u, config), plan_disassembly(u, config)
    assert first.removal_order == second.removal_order
    for a, b in zip(first.paths, second.paths, strict=True):
        assert np.array_equal(a.poses, b.poses)
    assert check_disassembly(u, first, TOL) == []


@pytest.mark.parametrize("strategy", ["default", "paper"])
def test_peg_leaves_its_u_first(strategy):
    u = peg_in_u()
    plan = _planned(u, strategy=strategy, timeout_s=PAPER_TIMEOUT_S)
    assert plan.removal_order == ("peg", "u")


def test_block_in_a_closed_box_leaves_after_an_enclosing_panel(boxed):
    plan = _planned(boxed)
    before = plan.removal_order[: plan.removal_order.index("block")]
    assert set(before) & {"top", "left", "right", "front", "back"}


def test_bookshelf_internal_shelves(tmp_path_factory):
    """Shelves touch only the walls beside them; a shelf may leave before the top and sides
    only through the open front or back (y), which the checker confirms path by path."""
    shelf = _model(tmp_path_factory, "bookshelf", shelves=3, columns=1)
    plan = _planned(shelf)
    order = plan.removal_order
    for name in (n for n in order if n.startswith("shelf")):
        enclosing = {"top", "left", "right"} & set(order[order.index(name) + 1 :])
        if enclosing == {"top", "left", "right"}:
            path = plan.path(name)
            travel = path.poses[-1][:3, 3] - path.poses[0][:3, 3]
            assert abs(travel[1]) > 0.5 * np.linalg.norm(travel), (name, travel)
    # Lifting the top shelf straight up while the top is there is a collision.
    upper = max(
        (n for n in order if n.startswith("shelf")), key=lambda n: shelf.part(n).centroid[2]
    )
    rest = [n for n in order if n != upper]
    errors = check_disassembly(shelf, _plan(shelf, [upper, *rest], [UP] * len(order)), TOL)
    assert any(f"'{upper}'" in e and "'top'" in e for e in errors)


@pytest.fixture(scope="module")
def cabinet_model(tmp_path_factory) -> Assembly:
    return _model(tmp_path_factory, "cabinet")


def test_cabinet_back_slides_out_along_its_grooves(cabinet_model):
    plan = _planned(cabinet_model)
    order = plan.removal_order
    assert order.index("top") < order.index("back")
    back = plan.path("back")
    # Captured in the side and bottom grooves, the back can only leave upward.
    assert back.poses[-1][2, 3] > back.poses[0][2, 3]


def test_cabinet_paper_strategy_outcome(cabinet_model):
    """The paper's strategy on the grooved cabinet: the top and sides start in exact fits
    (the back in their grooves), where only a straight lead-in gets RRT-Connect out; the
    back then leaves along its grooves. The paper's rules hold, the floor rule too."""
    plan = _planned(cabinet_model, strategy="paper", timeout_s=PAPER_TIMEOUT_S)
    order = plan.removal_order
    assert order.index("top") < order.index("back")
    assert order[-1] == "bottom"
    assert all(p.kind == "rrt" for p in plan.paths)


# --- impossible assemblies ----------------------------------------------------------------------


@pytest.mark.parametrize("strategy", ["default", "paper"])
def test_a_block_sealed_in_a_box_is_proven_to_have_no_plan(strategy):
    """Proven in every resting pose: the block lies in the shell's closed cavity, and the
    shell cannot go first (the block would be the first part placed, off the floor)."""
    cfg = PlanConfig(strategy=strategy, timeout_s=PAPER_TIMEOUT_S, rrt_time_s=0.5)
    with pytest.raises(NoPlanPossible) as caught:
        plan_disassembly(sealed_in_box(), cfg)
    text = str(caught.value)
    assert "closed cavity of shell" in text and "does not rest on the floor" in text, text


def test_linked_rings_are_not_proven_impossible():
    """The chain cannot come apart, but nothing here proves it: RRT-Connect only found no
    path within its budget, so the answer is BudgetExhausted (exit 3), not a proof."""
    with pytest.raises(BudgetExhausted) as caught:
        plan_disassembly(chain_interlock(), PlanConfig(timeout_s=PAPER_TIMEOUT_S, rrt_time_s=0.5))
    text = str(caught.value)
    assert "not proven impossible" in text
    assert "each of at most 2500 validity checks" in text
    assert all(name in text for name in ("ring_a", "ring_b", "ring_c")), text


@pytest.mark.parametrize(
    ("strategy", "queries"),
    [
        ("default", "1 RRT-Connect query in SE(3), each of at most 1000 validity checks"),
        ("paper", "1 RRT-Connect query (translation only) to the Alg. 2 goal, each of at most "
                  "1000 validity checks"),
    ],
)  # fmt: skip
def test_a_narrow_way_out_the_budget_misses_is_exit_3_not_no_plan(strategy, queries):
    """A way out exists (lift, then out through the window), found by no line or slide and
    not by RRT-Connect within its checks: the refusal says so, and what was tried."""
    asm = block_behind_window()
    lift_then_out = straight_poses(
        asm.part("block").T_world_part, [np.array([0.0, 0.0, 0.13]), np.array([0.4, 0.0, 0.0])]
    )
    assert CollisionWorld(asm, TOL).path_free("block", lift_then_out, ["shell"]) is None
    cfg = PlanConfig(
        strategy=strategy, orientation="as-is", rrt_time_s=0.2, timeout_s=PAPER_TIMEOUT_S
    )
    texts = []
    for _ in range(2):
        with pytest.raises(BudgetExhausted) as caught:
            plan_disassembly(asm, cfg)
        assert not isinstance(caught.value, NoPlanPossible)
        texts.append(str(caught.value))
    text = texts[0]
    assert "not proven impossible" in text and "block with shell present" in text, text
    assert "1 state of the search expanded" in text and queries in text
    assert "removing shell would leave block" in text  # the proven cut is listed too
    assert texts[1] == texts[0]  # counted in checks: the same answer every time


# --- random stacks and walls --------------------------------------------------------------------

_FEW = settings(
    max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


@_FEW
@given(seed=st.integers(0, 10_000), columns=st.integers(1, 3), height=st.integers(1, 3))
def test_random_stacks_plan_and_check(seed, columns, height):
    stack = box_stack(seed, columns=columns, max_height=height)
    _planned(stack, seed=seed)


@_FEW
@given(seed=st.integers(0, 10_000), rows=st.integers(1, 3), bricks=st.integers(2, 3))
def test_random_walls_plan_and_check(seed, rows, bricks):
    wall = box_wall(seed, rows=rows, bricks=bricks)
    _planned(wall, seed=seed)


@settings(max_examples=2, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_random_stacks_paper_strategy(seed):
    stack = box_stack(seed, columns=2, max_height=2)
    try:
        _planned(stack, strategy="paper", seed=seed, timeout_s=PAPER_TIMEOUT_S)
    except PlanningTimeout:
        pytest.fail(f"paper strategy timed out on a {len(stack.parts)}-box stack")


# --- external data ------------------------------------------------------------------------------


def _plan_or_reason(assembly: Assembly, **config) -> str:
    """'plan' (checked), or the reason of a refusal (proven, or a budget that says what
    it tried); a checker failure fails the test."""
    try:
        plan = plan_disassembly(assembly, PlanConfig(**config))
    except NoPlanPossible as error:
        assert error.reason
        return f"no plan: {error.reason}"
    except BudgetExhausted as error:
        assert "not proven impossible" in str(error) and error.tried
        return f"no plan within the budget: {error}"
    errors = check_disassembly(assembly, plan, TOL)
    assert errors == [], "\n".join(errors)
    return "plan"


@pytest.mark.skipif(not (DATA / "asap-beam").is_dir(), reason="ASAP beam data absent")
def test_asap_beam():
    beam = load_assembly(DATA / "asap-beam", units="cm")
    outcome = _plan_or_reason(beam)
    print(f"asap-beam: {outcome}")


@pytest.mark.skipif(not (DATA / "asap-beam").is_dir(), reason="ASAP beam data absent")
def test_asap_beam_paper_strategy():
    """Parts 3 and 6 sit in exact fits; the paper's RRT gets them out with lead-ins, and
    every path it returns passes the fine check."""
    beam = load_assembly(DATA / "asap-beam", units="cm")
    plan = _planned(beam, strategy="paper", timeout_s=PAPER_TIMEOUT_S)
    assert sorted(plan.removal_order) == sorted(beam.names)


IKEA = sorted(p.name for p in (DATA / "ikea-dev").iterdir()) if (DATA / "ikea-dev").is_dir() else []


@pytest.mark.slow
@pytest.mark.skipif(not IKEA, reason="IKEA dev set absent")
@pytest.mark.parametrize("model", IKEA)
def test_ikea_dev_set(model):
    furniture = load_assembly(DATA / "ikea-dev" / model, units="m")
    outcome = _plan_or_reason(furniture, timeout_s=120.0)
    print(f"{model}: {outcome}")


@pytest.mark.slow
@pytest.mark.skipif(
    not (DATA / "ikea-dev" / "table_lack_0825").is_dir(), reason="IKEA dev set absent"
)
def test_ikea_table_lack_auto_orientation():
    """Turned onto its side, a leg leaves diagonally past the top's carved overlap; the
    straight move must be certified between its sweep checks, or it deepens the overlap."""
    lack = load_assembly(DATA / "ikea-dev" / "table_lack_0825", units="m")
    plan = _planned(lack, orientation="auto", timeout_s=120.0)
    assert sorted(plan.removal_order) == sorted(lack.names)
