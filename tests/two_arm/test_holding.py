"""Two arms on every step: after the first part the other arm holds the assembly,
gripping any placed part with its own tool, or the step goes unheld only with the
proof that the parts placed stay put; and ``--tool auto`` says "No Plan Possible"
only when every pair of tools on offer is proven impossible."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import write_stl_folder

from furniplan.blueprint import load_assembly
from furniplan.check import check_two_arm_plan
from furniplan.config import PlanConfig
from furniplan.deadline import Termination
from furniplan.geometry import analyse_contacts
from furniplan.grasps import GraspOptions
from furniplan.io import plan_from_dict, plan_to_dict
from furniplan.plan import Plan
from furniplan.robot import VacuumTool
from furniplan.sequence import plan_disassembly
from furniplan.sim import stage_simulation
from furniplan.two_arm import (
    PAIR_BUDGETS,
    Failure,
    PlanCaches,
    Problem,
    Status,
    ToolPair,
    confirm_steady,
    plan_tool_pairs,
    plan_two_arm_assembly,
    steady,
    step_stage,
    workcell_for,
)

# A base plate with two bars on it: the 20 mm cup picks the 40 mm bars up, the 60 mm cup
# (which needs a flat disc 66 mm across) only the plate.
PLATE_AND_BARS = {
    "plate": ((0.40, 0.30, 0.018), (0.0, 0.0, 0.009)),
    "bar_a": ((0.30, 0.04, 0.04), (0.0, -0.08, 0.038)),
    "bar_b": ((0.30, 0.04, 0.04), (0.0, 0.08, 0.038)),
}


def _planned(folder, config: PlanConfig):
    assembly = load_assembly(folder, units="m")
    plan = plan_two_arm_assembly(assembly, plan_disassembly(assembly, config), config=config)
    result = check_two_arm_plan(plan, assembly)
    assert result.ok, result.problems
    return assembly, plan


def test_an_arm_that_picks_no_bar_holds_while_the_other_places_them(tmp_path):
    folder = write_stl_folder(tmp_path / "bars", PLATE_AND_BARS)
    config = PlanConfig(tools=(("A", "suction:20"), ("B", "suction:60")), timeout_s=600.0)
    assembly, plan = _planned(folder, config)
    by_part = {st.part: st for st in plan.steps}
    assert by_part["bar_a"].arm == by_part["bar_b"].arm == "A"
    # Arm B places nothing it cannot pick, yet holds every step after the first.
    for st in plan.steps[1:]:
        assert st.hold_arm == "B" and st.held_part in [s.part for s in plan.steps[: st.index]]
    assert plan.stats["holds_taken"] >= 1
    back = plan_from_dict(json.loads(json.dumps(plan_to_dict(plan))))
    assert [(s.hold_arm, s.held_part, s.unheld, s.fasten) for s in back.steps] == [
        (s.hold_arm, s.held_part, s.unheld, s.fasten) for s in plan.steps
    ]
    # A simulator that saw the parts move turns each step left to statics into one that
    # relies on fastening; the holds stay.
    problem = _problem(assembly, plan, config)
    moved = confirm_steady(problem, plan, lambda model, stage: "part 'bar_a' moves 3 mm")
    assert isinstance(moved, Plan)
    for a, b in zip(plan.steps[1:], moved.steps[1:], strict=True):
        assert b.hold_arm == a.hold_arm and b.held_part == a.held_part
        assert b.fasten == (a.fasten or "unfastened, in the simulator part 'bar_a' moves 3 mm")


def _problem(assembly, plan, config: PlanConfig) -> Problem:
    contacts = analyse_contacts(assembly, config.tolerances)
    return Problem.build(assembly, contacts, plan.disassembly, workcell_for(config), config)


def test_a_step_goes_unheld_only_with_the_proof_that_the_parts_stay_put(tmp_path):
    # Arm B's 200 mm cup finds no flat disc to hold on these parts (the plate is 200 mm
    # wide): every step after the first goes unheld, each with the quasi-static proof
    # that the parts placed stay put (blocks set down on a plate).
    boxes = {
        "plate": ((0.30, 0.20, 0.018), (0.0, 0.0, 0.009)),
        "block_a": ((0.10, 0.10, 0.10), (-0.08, 0.0, 0.068)),
        "block_b": ((0.10, 0.10, 0.10), (0.08, 0.0, 0.068)),
    }
    config = PlanConfig(tools=(("A", "suction:30"), ("B", "suction:200")), timeout_s=600.0)
    assembly, plan = _planned(write_stl_folder(tmp_path / "blocks", boxes), config)
    for st in plan.steps[1:]:
        assert st.hold_arm is None
        assert "stay put without a holder" in st.unheld and "quasi-static" in st.unheld
    # The same check: a block with nothing under it (the plate taken away) falls, and
    # holding it keeps it still.
    problem = _problem(assembly, plan, config)
    caches = PlanCaches()
    assert steady(problem, caches, ("plate", "block_a"), None, "block_b").stays
    alone = steady(problem, caches, ("block_a",), None, None)
    assert not alone.stays and alone.part == "block_a"
    assert steady(problem, caches, ("block_a",), "block_a", None).stays
    # MuJoCo confirms each unheld step; had it seen a block move, the plan would be void.
    simulate = stage_simulation(config)
    assert isinstance(confirm_steady(problem, plan, simulate), Plan)
    void = confirm_steady(problem, plan, lambda model, stage: "part 'block_a' moves 3 mm")
    assert isinstance(void, Failure) and void.status is Status.BUDGET
    assert "would go unheld, but in the simulator part 'block_a' moves 3 mm" in void.text
    # The simulator's own answer: a block pushed on nothing falls.
    stage = step_stage(problem.statics, plan.disassembly, ["block_a"], None, "block_b", 10.0)
    assert "part 'block_a' moves" in simulate(problem.statics, stage)


def test_validate_physics_finds_a_step_left_unheld_that_would_move():
    from dataclasses import replace

    from furniplan.pipeline import plan_path
    from furniplan.sim import validate_plan

    table = Path(__file__).resolve().parents[2] / "examples" / "table"
    planned = plan_path(table, units="mm")
    plan, assembly = planned.plan, planned.assembly
    report = validate_plan(plan, assembly, physics=True)
    assert report.ok and not report.unsteady, report.summary()
    # A held step whose parts slide unfastened (the statics says so), claimed unheld: in
    # MuJoCo the parts placed move under its insertion push.
    k = next(st.index for st in plan.steps if st.fasten)
    bare = replace(plan.steps[k], hold_arm=None, held_part=None, unheld="claimed", fasten="")
    steps = (*plan.steps[:k], bare, *plan.steps[k + 1 :])
    report = validate_plan(replace(plan, steps=steps), assembly, physics=True)
    assert not report.ok
    assert len(report.unsteady) == 1 and report.unsteady[0].startswith(f"step {k + 1} ")


def _fails(status: Status, why: str) -> Failure:
    return Failure(status, why, why)


def test_auto_tools_are_no_plan_possible_only_when_every_pair_is_proven():
    cup = VacuumTool()
    pairs = [ToolPair({"A": cup, "B": cup}, (), 0, 0), ToolPair({"A": cup, "B": cup}, (), 0, 0)]
    term = Termination.within(60.0)
    proven = iter([_fails(Status.IMPOSSIBLE, "no order"), _fails(Status.IMPOSSIBLE, "no reach")])
    out = plan_tool_pairs(pairs, None, lambda tools, t: next(proven), term)  # type: ignore[arg-type]
    assert isinstance(out, Failure) and out.status is Status.IMPOSSIBLE
    assert "no order" in out.text and "no reach" in out.text
    # One pair ended for its work budget, again with the larger one: not a proof, exit 3.
    mixed = iter([_fails(Status.IMPOSSIBLE, "no order"), _fails(Status.BUDGET, "checks"),
                  _fails(Status.BUDGET, "more checks")])  # fmt: skip
    budgets = []

    def plan_pair(tools, t):
        budgets.append(t.budget_checks)
        return next(mixed)

    out = plan_tool_pairs(pairs, None, plan_pair, term)  # type: ignore[arg-type]
    assert isinstance(out, Failure) and out.status is Status.BUDGET
    assert "not proven impossible" in out.text and "more checks" in out.text
    assert budgets == [PAIR_BUDGETS[0], PAIR_BUDGETS[0], PAIR_BUDGETS[1]]


def test_a_pairs_work_counts_the_jaw_search_beside_the_validity_checks(tmp_path):
    # The jaws' grasp search takes as much of a plan's time as its validity checks: a
    # budget that counted checks alone would let a jaw pair run on unbounded.
    from furniplan.grasps import WORK, antipodal_candidates
    from furniplan.robot import make_tool
    from furniplan.two_arm import JAW_FRAME_CHECKS, PlanStats

    assembly = load_assembly(write_stl_folder(tmp_path / "bars", PLATE_AND_BARS), units="m")
    stats = PlanStats()
    before = WORK.tested
    assert antipodal_candidates(
        assembly.part("bar_a"), assembly, make_tool("2f85"), options=GraspOptions(seed=7)
    )
    tried = WORK.tested - before
    assert tried > 0 and stats.work() == JAW_FRAME_CHECKS * tried


def test_the_shipped_bookshelf_is_held_on_every_step_after_the_first():
    folder = Path(__file__).resolve().parents[2] / "examples" / "bookshelf"
    assembly = load_assembly(folder, units="mm")
    config = PlanConfig(timeout_s=900.0)
    plan = plan_two_arm_assembly(assembly, plan_disassembly(assembly, config), config=config)
    result = check_two_arm_plan(plan, assembly)
    assert result.ok, result.problems
    for st in plan.steps[1:]:
        assert st.hold_arm is not None or st.unheld, st
    assert plan.tool_choice is not None
    back = plan_from_dict(json.loads(json.dumps(plan_to_dict(plan))))
    assert back.tool_choice == plan.tool_choice
    assert np.isfinite(plan.duration_s)


@pytest.mark.parametrize("tool", ["suction:abc", "suction:500", "2f85:30"])
def test_a_tool_spec_that_means_nothing_is_refused(tool):
    from furniplan.errors import ConfigError
    from furniplan.robot import parse_tools

    with pytest.raises(ConfigError, match="tool"):
        parse_tools(f"A={tool},B=2f85")


def test_each_resting_pose_gets_the_work_budget_afresh(monkeypatch):
    # A pose whose search runs out of work does not leave the next pose none: with
    # `--tool auto` a pair's budget is per pose, so a pose where every attempt fails
    # slowly is left for the next, and the pair is tried again in the next round.
    from furniplan.two_arm import ArmRequest, plan_poses, pose_turns

    folder = Path(__file__).resolve().parents[2] / "examples" / "table"
    assembly = load_assembly(folder, units="mm")
    config = PlanConfig(orientation="auto")
    request = ArmRequest(assembly, None, config, workcell_for(config))
    seen = []

    def every_pose_runs_out(request, search, max_failed):
        termination = search.termination
        seen.append((termination.budget_checks, termination.spent.checks))
        termination.spent.checks += termination.budget_checks
        return Failure(Status.BUDGET, "out of work", "out of work", reach="pose")

    monkeypatch.setattr(pose_turns, "continue_orders", every_pose_runs_out)
    out = plan_poses(request, plan_disassembly(assembly, config), Termination.within(300.0, 1000))
    assert isinstance(out, Failure) and out.status is Status.BUDGET
    assert len(seen) > 1 and all(s == (1000, 0) for s in seen), seen


def test_pairs_whose_arms_both_place_rank_before_pairs_that_hold_more():
    # Jaws that pick nothing up but hold everything, beside a cup that picks every part:
    # the cup on both arms alternates placer and holder; a cup beside the jaws leaves one
    # arm to place every part while the other makes room for each. Holds break ties.
    from furniplan.robot import make_tool
    from furniplan.two_arm import Coverage, PickVerdict, ranked_pairs

    cup, jaws = VacuumTool(), make_tool("2f85")
    parts = ("p", "q")
    verdicts = {(p, t.spec): PickVerdict(t is cup) for p in parts for t in (cup, jaws)}
    holds = {(t.spec, a, p): t is jaws for t in (cup, jaws) for a in "AB" for p in parts}
    pairs = ranked_pairs(Coverage(parts, (cup, jaws), verdicts), ("A", "B"), holds)
    first = ["A=suction:30,B=suction:30", "A=suction:30,B=2f85", "A=2f85,B=suction:30"]
    assert [p.specs for p in pairs[:3]] == first
    assert pairs[-1].uncovered == parts  # jaws on both arms pick nothing up


def test_the_simulators_confirmation_keeps_the_commands_deadline():
    # The plan's steps left to statics are simulated once on the final plan; past the
    # command's deadline that is a timeout (exit 3), not a plan returned late.
    import lzma
    import time

    from furniplan import deadline
    from furniplan.errors import PlanningTimeout
    from furniplan.two_arm import simulated_moves

    shipped = Path(__file__).parents[1] / "data" / "box_on_its_side_plan_2.0.json.xz"
    plan = plan_from_dict(json.loads(lzma.decompress(shipped.read_bytes())))
    deadline.start(1e-6)
    time.sleep(0.01)
    try:
        with pytest.raises(PlanningTimeout) as info:
            simulated_moves(None, plan, 20.0, lambda model, stage: "")  # type: ignore[arg-type]
    finally:
        deadline.stop()
    assert "confirmed in the simulator" in info.value.tried
