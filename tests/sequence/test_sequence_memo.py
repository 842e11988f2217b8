"""The disassembly planner's memo across calls (``sequence/memo.py``): a call for another
order reuses what the first call swept, and returns what a fresh call returns."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fixtures_geometry import block_behind_window

from furniplan.blueprint import load_assembly
from furniplan.config import PlanConfig
from furniplan.errors import BudgetExhausted
from furniplan.geometry import Assembly, CollisionWorld
from furniplan.sequence import (
    DisassemblyPlan,
    Exclusions,
    RrtMemo,
    RRTRemover,
    SequenceMemo,
    plan_disassembly,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def bookshelf() -> Assembly:
    return load_assembly(EXAMPLES / "bookshelf", units="mm")


def _same_plan(a: DisassemblyPlan, b: DisassemblyPlan) -> None:
    assert a.removal_order == b.removal_order
    np.testing.assert_array_equal(a.T_world_assembly, b.T_world_assembly)
    for p, q in zip(a.paths, b.paths, strict=True):
        assert (p.part, p.kind, p.obstacles) == (q.part, q.kind, q.obstacles)
        np.testing.assert_array_equal(p.poses, q.poses)
    assert a.stats.nodes_expanded == b.stats.nodes_expanded
    assert a.stats.rrt_calls == b.stats.rrt_calls


def _avoiding(plan: DisassemblyPlan, step: int) -> Exclusions:
    """The exclusion the two-arm planner asks for when placing step ``step`` failed."""
    order = plan.assembly_order
    return Exclusions(forbidden=frozenset({(frozenset(order[: step + 1]), order[step])}))


def test_a_second_call_reuses_the_posed_library_and_plans_as_a_fresh_one(bookshelf):
    config = PlanConfig(seed=0, orientation="as-is")
    memo = SequenceMemo()
    first = plan_disassembly(bookshelf, config, memo=memo)
    kept = memo.posed(np.eye(4), config)
    assert kept is not None and kept.assembly is bookshelf
    swept = kept.moves.lines_built
    assert swept == len(bookshelf.names)  # every part's lines, swept once
    paths_known = len(kept.moves.free_of)
    assert paths_known > 0

    exclude = _avoiding(first, 1)
    again = plan_disassembly(bookshelf, config, exclude=exclude, memo=memo)
    fresh = plan_disassembly(bookshelf, config, exclude=exclude)

    assert again.assembly_order != first.assembly_order
    _same_plan(again, fresh)
    # Nothing swept again, the same world asked far less.
    assert memo.posed(np.eye(4), config) is kept and memo.poses == 1
    assert kept.moves.lines_built == swept
    assert again.stats.collision_checks < fresh.stats.collision_checks
    assert again.stats.time_s["lines"] < fresh.stats.time_s["lines"]


def test_calls_in_other_resting_poses_keep_each_pose_and_plan_as_fresh_ones(bookshelf):
    config = PlanConfig(seed=0, orientation="auto")
    memo = SequenceMemo()
    first = plan_disassembly(bookshelf, config, memo=memo)
    turned = Exclusions(skip_poses=(first.T_world_assembly,))
    second = plan_disassembly(bookshelf, config, exclude=turned, memo=memo)
    assert not np.allclose(second.T_world_assembly, first.T_world_assembly)
    _same_plan(second, plan_disassembly(bookshelf, config, exclude=turned))
    kept = memo.poses
    assert kept >= 2
    swept = memo.posed(second.T_world_assembly, config)
    assert swept is not None
    built = swept.moves.lines_built

    # Another order in the second pose: its pose's kept world and moves serve it.
    both = Exclusions(_avoiding(second, 1).forbidden, turned.skip_poses)
    third = plan_disassembly(bookshelf, config, exclude=both, memo=memo)
    _same_plan(third, plan_disassembly(bookshelf, config, exclude=both))
    assert memo.poses == kept
    assert swept.moves.lines_built == built


def test_a_memo_serves_one_assembly(bookshelf):
    memo = SequenceMemo()
    config = PlanConfig(seed=0, orientation="as-is")
    plan_disassembly(bookshelf, config, memo=memo)
    other = load_assembly(EXAMPLES / "bookshelf", units="mm")
    with pytest.raises(ValueError, match="one assembly"):
        plan_disassembly(other, config, memo=memo)


def test_rrt_answers_are_kept_by_part_and_obstacles_and_each_search_counts_its_own():
    """A query cut by its budget of checks, asked again by another search of the same
    posed assembly: answered from the memo, counted as that search's query, no time."""
    asm = block_behind_window()
    config = PlanConfig(orientation="as-is", rrt_time_s=0.2, timeout_s=60.0)
    memo = SequenceMemo()
    texts = []
    for kept in (memo, memo, None):
        with pytest.raises(BudgetExhausted) as caught:
            plan_disassembly(asm, config, memo=kept)
        texts.append(str(caught.value))
    assert texts[1] == texts[0] == texts[2]
    assert "1 RRT-Connect query in SE(3)" in texts[1]
    posed = memo.posed(np.eye(4), config)
    assert posed is not None
    assert [a.move for a in posed.rrt.values()] == [None]

    world = CollisionWorld(asm, config.tolerances)
    shared: RrtMemo = {}
    removers = [
        RRTRemover(asm, world, config.tolerances, time_s=0.2, seed=0, margin_m=0.01, memo=shared)
        for _ in range(2)
    ]
    for r in removers:
        assert r.attempt("block", frozenset({"shell"})) is None
    first, second = removers
    assert (first.calls, first.reused, second.calls, second.reused) == (1, 0, 1, 1)
    assert first.time_spent_s > 0.0 and second.time_spent_s == 0.0
    assert second.why("block", frozenset({"shell"})) == first.why("block", frozenset({"shell"}))
