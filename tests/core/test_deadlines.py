"""Running out of time is never a proof: every planner ends a passed deadline in
``PlanningTimeout`` (exit 3) saying what it tried, and ``NoPlanPossible`` (exit 2)
stays for what was proven."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from furniplan import deadline
from furniplan.blueprint import load_assembly
from furniplan.config import PlanConfig
from furniplan.errors import BudgetExhausted, NoPlanPossible, PlanningTimeout
from furniplan.geometry import analyse_contacts
from furniplan.motion import RrtQuery, RrtSettings, rrt_connect
from furniplan.sequence import plan_disassembly
from furniplan.two_arm import (
    Failure,
    Status,
    orchestrator,
    plan_two_arm_assembly,
    pose_turns,
    refusal,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(autouse=True)
def _no_command_deadline():
    deadline.stop()
    yield
    deadline.stop()


@pytest.fixture(scope="module")
def box():
    assembly = load_assembly(EXAMPLES / "box", units="mm")
    contacts = analyse_contacts(assembly)
    return assembly, contacts, plan_disassembly(assembly, PlanConfig(), contacts=contacts)


def test_the_deadline_names_its_phase_and_what_was_tried():
    deadline.start(0.05)
    with deadline.phase("drawing figures"), pytest.raises(PlanningTimeout) as e:
        time.sleep(0.1)
        deadline.check(tried="3 orders")
    assert "while drawing figures" in str(e.value) and "tried: 3 orders" in str(e.value)
    assert "not proven impossible" in str(e.value)
    assert e.value.phase == "drawing figures"
    deadline.stop()
    deadline.check()  # no deadline: never raises


def test_a_planner_stops_at_the_command_deadline_not_only_its_own(box):
    assembly, contacts, _ = box
    deadline.start(1e-9)
    with pytest.raises(PlanningTimeout, match="not proven impossible"):
        plan_disassembly(assembly, PlanConfig(timeout_s=1e6), contacts=contacts)


def test_arm_planning_past_its_deadline_is_a_timeout(box):
    assembly, contacts, sequence = box
    deadline.start(1e-3)
    with pytest.raises(PlanningTimeout) as e:
        plan_two_arm_assembly(assembly, sequence, contacts=contacts)
    assert not isinstance(e.value, NoPlanPossible)


# The orchestrator decides from the statuses its planners return: an order whose
# every attempt failed for a proven cause, its step 2 the one that failed.
def _order_fails(*args, **kwargs) -> Failure:
    return refusal("step 2 (placing part 'left') failed: no grasp", False, step=1)


def test_a_failed_order_with_no_time_left_is_a_timeout_listing_it(box, monkeypatch):
    assembly, contacts, sequence = box
    monkeypatch.setattr(orchestrator, "plan_attempts", _order_fails)
    with pytest.raises(PlanningTimeout) as e:
        plan_two_arm_assembly(
            assembly, sequence, config=PlanConfig(timeout_s=1e-9), contacts=contacts
        )
    assert "order 1: step 2 (placing part 'left') failed" in str(e.value)


def test_a_resequence_that_times_out_is_a_timeout_not_a_proof(box, monkeypatch):
    assembly, contacts, sequence = box

    def slow(*args, **kwargs):
        raise PlanningTimeout("no plan found in 1 s; not proven impossible")

    monkeypatch.setattr(orchestrator, "plan_attempts", _order_fails)
    monkeypatch.setattr(orchestrator, "plan_disassembly", slow)
    with pytest.raises(PlanningTimeout) as e:
        plan_two_arm_assembly(assembly, sequence, contacts=contacts)
    assert not isinstance(e.value, BudgetExhausted)
    assert "order 1: step 2 (placing part 'left') failed" in str(e.value)


def test_a_resequence_that_proves_no_other_order_stays_a_proof(box, monkeypatch):
    assembly, contacts, sequence = box

    def none_left(*args, **kwargs):
        raise NoPlanPossible("no disassembly found")

    monkeypatch.setattr(orchestrator, "plan_attempts", _order_fails)
    monkeypatch.setattr(orchestrator, "plan_disassembly", none_left)
    cups = PlanConfig().with_tools({"A": "suction", "B": "suction"})  # jaw grasps prove nothing
    with pytest.raises(NoPlanPossible, match="no other assembly order"):
        plan_two_arm_assembly(assembly, sequence, config=cups, contacts=contacts)


def _cut_by_budget(*args, **kwargs):
    raise BudgetExhausted(
        "no disassembly found within the sampling budget, not proven impossible: "
        "1 removal cut only because no path was found within the budget",
        "planning the sequence",
        "3 states of the search expanded",
    )


def test_a_resequence_cut_by_the_sampling_budget_stays_exit_3(box, monkeypatch):
    assembly, contacts, sequence = box
    monkeypatch.setattr(orchestrator, "plan_attempts", _order_fails)
    monkeypatch.setattr(orchestrator, "plan_disassembly", _cut_by_budget)
    with pytest.raises(BudgetExhausted) as e:
        plan_two_arm_assembly(assembly, sequence, contacts=contacts)
    assert not isinstance(e.value, NoPlanPossible)
    text = str(e.value)
    assert "order 1: step 2 (placing part 'left') failed" in text
    assert "no other assembly order was found" in text
    assert "not proven impossible" in text and "time ran out" not in text


def test_another_pose_cut_by_the_sampling_budget_stays_exit_3(box, monkeypatch):
    from furniplan import pipeline

    assembly, contacts, sequence = box

    def unreachable(*args, **kwargs) -> Failure:
        return Failure(Status.IMPOSSIBLE, "step 1: out of reach", "step 1: out of reach")

    monkeypatch.setattr(pose_turns, "continue_orders", unreachable)
    monkeypatch.setattr(orchestrator, "plan_disassembly", _cut_by_budget)
    with pytest.raises(BudgetExhausted) as e:
        pipeline.plan_arms(assembly, sequence, PlanConfig(orientation="auto"), contacts)
    text = str(e.value)
    assert "as-is: step 1: out of reach" in text and "not proven impossible" in text


def test_other_poses_left_untried_at_the_deadline_are_a_timeout(box, monkeypatch):
    from furniplan import pipeline

    assembly, contacts, sequence = box

    def unreachable(*args, **kwargs) -> Failure:
        return Failure(Status.IMPOSSIBLE, "step 1: out of reach", "step 1: out of reach")

    def slow(*args, **kwargs):
        raise PlanningTimeout("no plan found; not proven impossible")

    monkeypatch.setattr(pose_turns, "continue_orders", unreachable)
    monkeypatch.setattr(orchestrator, "plan_disassembly", slow)
    config = PlanConfig(orientation="auto")
    with pytest.raises(PlanningTimeout) as e:
        pipeline.plan_arms(assembly, sequence, config, contacts)
    assert "as-is" in str(e.value) and "out of reach" in str(e.value)


def test_rrt_budget_is_counted_in_checks_and_the_deadline_raises():
    def boxed_in(T):  # free only inside |p| < 0.4: the goal at 0.8 is never reached
        return bool(np.abs(T[:3, 3]).max() < 0.4 or np.abs(T[:3, 3]).max() > 0.5)

    start, goal = np.eye(4), np.eye(4)
    goal[0, 3] = 0.8
    bounds = np.array([[-1.0] * 3, [1.0] * 3])
    query = RrtQuery(start, goal, bounds)
    settings = RrtSettings(0.02, space="R3", time_s=0.05, seed=3)
    a = rrt_connect(boxed_in, query, settings)
    b = rrt_connect(boxed_in, query, settings)
    assert not a.found and a.checks == b.checks  # the same budget, whatever the load
    with pytest.raises(PlanningTimeout):
        rrt_connect(boxed_in, query, replace(settings, deadline=0.0))


def test_paper_strategy_past_the_deadline_is_a_timeout(box):
    assembly, contacts, _ = box
    config = dataclasses.replace(PlanConfig(), strategy="paper", timeout_s=1e-9)
    with pytest.raises(PlanningTimeout):
        plan_disassembly(assembly, config, contacts=contacts)
