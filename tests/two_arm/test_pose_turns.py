"""Resting poses take turns: a pose whose orders keep failing gives way to the next
after a few, and goes on from where it stopped once every pose had its turn."""

from __future__ import annotations

from pathlib import Path

from furniplan.blueprint import load_assembly
from furniplan.check import check_disassembly, check_two_arm_plan
from furniplan.config import PlanConfig
from furniplan.deadline import Termination
from furniplan.models import write_model
from furniplan.pipeline import plan_path
from furniplan.sequence import plan_disassembly
from furniplan.two_arm import ArmRequest, Failure, Status, plan_poses, pose_turns, workcell_for

TABLE = Path(__file__).resolve().parents[2] / "examples" / "table"


def test_a_failing_pose_gives_way_and_then_goes_on(monkeypatch):
    assembly = load_assembly(TABLE, units="mm")
    config = PlanConfig(orientation="auto")
    request = ArmRequest(assembly, None, config, workcell_for(config))
    calls = []

    def no_order_plans(request, search, max_failed):
        # Each pose fails a turn's worth of orders, then, gone on with, every other.
        turns = [s for s, _ in calls].count(search)
        calls.append((search, max_failed))
        if turns == 0 and max_failed is not None:
            return None
        return Failure(Status.IMPOSSIBLE, "no order", "no order")

    monkeypatch.setattr(pose_turns, "continue_orders", no_order_plans)
    out = plan_poses(request, plan_disassembly(assembly, config), Termination.within(300.0))
    assert isinstance(out, Failure) and out.status is Status.IMPOSSIBLE
    poses = list(dict.fromkeys(s for s, _ in calls))
    assert len(poses) > 2
    # Every pose has its turn first, the first again only after the last's.
    n = len(poses)
    assert [s for s, _ in calls[:n]] == poses
    assert all(cap == pose_turns.ORDERS_PER_TURN for _, cap in calls[:n])
    assert [s for s, _ in calls[n:]] == poses
    # The same search goes on, the last without a limit: no other pose is left.
    assert calls[-1][1] is None
    assert len({s.sequence.T_world_assembly.tobytes() for s in poses}) == n


def test_as_is_takes_no_turns(monkeypatch):
    assembly = load_assembly(TABLE, units="mm")
    config = PlanConfig(orientation="as-is")
    request = ArmRequest(assembly, None, config, workcell_for(config))
    caps = []

    def fails(request, search, max_failed=None):
        caps.append(max_failed)
        return Failure(Status.IMPOSSIBLE, "no order", "no order")

    monkeypatch.setattr("furniplan.two_arm.orchestrator.continue_orders", fails)
    out = plan_poses(request, plan_disassembly(assembly, config), Termination.within(300.0))
    assert isinstance(out, Failure) and caps == [None]


def test_a_bookshelf_with_a_divider_plans(tmp_path):
    # Standing, its divider's faces are reachable only from inside the case: every
    # order fails in a few seconds, dozens of them. Lying on its back it plans.
    folder = tmp_path / "shelf"
    write_model("bookshelf", folder, columns=2, shelves=2)
    outcome = plan_path(folder, units="mm")
    plan = outcome.plan
    assert check_disassembly(outcome.assembly, plan.disassembly) == []
    result = check_two_arm_plan(plan, outcome.assembly)
    assert result.ok, result.problems
    assert all(st.hold_arm is not None for st in plan.steps[1:])
