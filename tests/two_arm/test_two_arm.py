"""Two-arm planning: timing, joint motions, Cartesian following, the reach report,
the sequence fallback loop, and end-to-end plans checked by the independent
checker (small assemblies here; the shipped examples in test_examples.py)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import trimesh
from conftest import write_stl_folder

from furniplan.blueprint import load_assembly
from furniplan.check import check_two_arm_plan
from furniplan.config import PlanConfig
from furniplan.deadline import Termination
from furniplan.errors import BudgetExhausted, NoPlanPossible
from furniplan.io import plan_from_dict, plan_to_dict
from furniplan.models import write_model
from furniplan.motion import (
    JointSearch,
    ToolSpeeds,
    joint_path,
    plan_joint_path,
    time_path,
    time_tool_line,
    time_waypoints,
)
from furniplan.robot import default_workcell
from furniplan.sequence import plan_disassembly
from furniplan.two_arm import (
    ArmRequest,
    Failure,
    Status,
    error_of,
    follow,
    line_poses,
    plan_attempts,
    plan_orders,
    plan_two_arm_assembly,
    refusal,
    workcell_for,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _check(plan, assembly, dp):
    tool = default_workcell().tool
    return check_two_arm_plan(
        plan,
        assembly,
        tool_length_m=tool.length_m,
        cup_diameter_m=tool.cup_diameter_m,
    )


def test_timing_keeps_speed_and_acceleration_limits():
    q = np.array([[0, 0, 0, 0, 0, 0], [1.0, 0.5, 0, 0, 0, 0], [1.0, 1.0, 1.0, 0, 0, 0]])
    v, a = np.full(6, np.pi), np.full(6, 4.0)
    timed = time_path(q, v, a, stop_at_corners=True)
    assert np.all(np.diff(timed.times) > 0)
    vel = np.diff(timed.q, axis=0) / np.diff(timed.times)[:, None]
    assert np.abs(vel).max() <= np.pi * (1 + 1e-9)
    acc = np.diff(vel, axis=0) / np.diff(timed.times)[1:, None]
    assert np.abs(acc).max() <= 4.0 * (1 + 1e-6)
    np.testing.assert_allclose(timed.q[[0, -1]], q[[0, -1]])


def test_a_tool_line_is_slow_only_near_contact():
    # A 0.2 m line down to a part: slow over its last 3 cm, up to 1 m/s before.
    wc = default_workcell()
    kin, coll = wc.kinematics("A"), wc.collision_model("A")
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = [0.1, 0.1, 0.35]
    res = follow(kin, coll, line_poses(T, np.array([0.0, 0.0, -0.2])), kin.ik(T)[0].q,
                 step_m=0.005)  # fmt: skip
    q = res.q
    tcp = kin.tcp(q)[:, :3, 3]
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(tcp, axis=0), axis=1))])
    slow = along >= along[-1] - 0.03
    v, a = wc.arm.max_speed_rad_s, wc.arm.max_accel_rad_s2
    timed = time_tool_line(q, v, a, tcp, slow, ToolSpeeds(slow_m_s=0.25, free_m_s=1.0))
    all_slow = time_waypoints(q, v, a, tcp=tcp, tcp_speed_m_s=0.25)
    assert timed is not None and all_slow is not None
    np.testing.assert_array_equal(timed.q, q)  # the geometry stays
    assert timed.duration_s < 0.8 * all_slow.duration_s
    dt = np.diff(timed.times)
    speed = np.linalg.norm(np.diff(tcp, axis=0), axis=1) / dt
    near = slow[1:] | slow[:-1]
    assert speed[near].max() <= 0.25 * (1 + 1e-9)
    assert speed.max() <= 1.0 * (1 + 1e-9) and speed.max() > 0.3
    assert (np.abs(np.diff(q, axis=0)) / dt[:, None] <= v * (1 + 1e-9)).all()


def test_joint_path_avoids_a_blocked_region_and_is_repeatable():
    # Joint 1 may not pass through [0.4, 0.6] unless joint 2 is above 0.5.
    def valid(q):
        return not (0.4 <= q[0] <= 0.6 and q[1] < 0.5)

    lo, hi = np.full(6, -np.pi), np.full(6, np.pi)
    a, b = np.zeros(6), np.r_[1.0, np.zeros(5)]
    runs = [plan_joint_path(valid, a, b, (lo, hi), JointSearch(0.01, 2.0, 7))
            for _ in range(2)]  # fmt: skip
    assert runs[0].found and runs[0].rrt
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    path = runs[0].q
    for qa, qb in zip(path[:-1], path[1:], strict=True):
        for u in np.linspace(0, 1, 200):
            assert valid(qa + u * (qb - qa))


def test_a_lazy_path_through_a_thin_wall_is_searched_again_in_full(monkeypatch):
    # A wall 0.012 rad thick across joint 1 (below joint 2 = 0.5): the full resolution
    # (0.01) never steps over it, the lazy edges (LAZY_FACTOR times coarser) can. A lazy
    # path through it is refused, and the answer is the one of a search checked in full.
    def valid(q):
        return not (abs(q[0] - 0.5) < 0.006 and q[1] < 0.5)

    lo, hi = np.full(6, -np.pi), np.full(6, np.pi)
    a, b = np.zeros(6), np.r_[1.0, np.zeros(5)]
    for seed in (1, 2, 3):
        lazy = plan_joint_path(valid, a, b, (lo, hi), JointSearch(0.01, 2.0, seed))
        with monkeypatch.context() as m:
            m.setattr(joint_path, "LAZY_FACTOR", 1)
            full = plan_joint_path(valid, a, b, (lo, hi), JointSearch(0.01, 2.0, seed))
        assert lazy.found and full.found
        np.testing.assert_array_equal(lazy.q, full.q)
        assert lazy.checks > full.checks  # the refused lazy pass counted too
        for qa, qb in zip(lazy.q[:-1], lazy.q[1:], strict=True):
            assert all(valid(qa + u * (qb - qa)) for u in np.linspace(0, 1, 400))


def test_joint_path_search_stops_on_its_check_budget():
    # A wall across joint 1: no path; the search stops after its budget of checks.
    def valid(q):
        return not (0.4 <= q[0] <= 0.6)

    lo, hi = np.full(6, -np.pi), np.full(6, np.pi)
    a, b = np.zeros(6), np.r_[1.0, np.zeros(5)]
    res = plan_joint_path(valid, a, b, (lo, hi), JointSearch(0.01, 0.2, 3))
    again = plan_joint_path(valid, a, b, (lo, hi), JointSearch(0.01, 0.2, 3))
    assert not res.found and res.rrt
    assert res.checks == again.checks
    search = JointSearch(0.01, 0.2, 3)
    bad_goal = plan_joint_path(valid, a, np.r_[0.5, np.zeros(5)], (lo, hi), search)
    assert not bad_goal.found and bad_goal.status == "Invalid goal"


def test_follow_a_straight_tool_line_on_one_branch():
    wc = default_workcell()
    kin, coll = wc.kinematics("A"), wc.collision_model("A")
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # tool pointing down
    T[:3, 3] = [0.1, 0.1, 0.2]
    q0 = kin.ik(T)[0].q
    res = follow(kin, coll, line_poses(T, np.array([0.0, 0.0, 0.15])), q0, step_m=0.005)
    assert res.found
    tips = kin.tcp(res.q)[:, :3, 3]
    assert np.abs(tips[:, :2] - T[:2, 3]).max() < 1e-6
    assert kin.branch(res.q[0]) == kin.branch(res.q[-1])
    steps = [coll.max_displacement(a, b) for a, b in zip(res.q[:-1], res.q[1:], strict=True)]
    assert max(steps) <= 0.005 + 1e-12


def test_scaled_assembly_fails_with_the_reach_reason(tmp_path):
    src = tmp_path / "shelf"
    write_model("bookshelf", src)
    big = tmp_path / "big"
    big.mkdir()
    for f in src.glob("*.stl"):
        trimesh.load(f).apply_scale(3.0).export(big / f.name)
    assembly = load_assembly(big, units="mm")
    plan = plan_disassembly(assembly, PlanConfig())
    with pytest.raises(NoPlanPossible, match="out of reach of both arms"):
        plan_two_arm_assembly(assembly, plan)


# A plate on the floor and two blocks on it (metres): three placements, A, B, A.
_PLATE_AND_BLOCKS = {
    "plate": ((0.30, 0.20, 0.02), (0.0, 0.0, 0.01)),
    "block_a": ((0.10, 0.10, 0.06), (-0.08, 0.0, 0.05)),
    "block_b": ((0.10, 0.10, 0.06), (0.08, 0.0, 0.05)),
}


@pytest.fixture(scope="module")
def small_plan(tmp_path_factory):
    folder = write_stl_folder(tmp_path_factory.mktemp("plate") / "blue", _PLATE_AND_BLOCKS)
    assembly = load_assembly(folder, units="m")
    config = PlanConfig(seed=3)
    dp = plan_disassembly(assembly, config)
    return assembly, dp, config, plan_two_arm_assembly(assembly, dp, config=config)


def test_small_assembly_plans_and_passes_the_checker(small_plan):
    assembly, dp, _, plan = small_plan
    assert plan.status == "planned"
    assert [s.part for s in plan.steps] == list(dp.assembly_order)
    result = _check(plan, assembly, plan.disassembly)
    assert result.ok, result.problems
    assert result.samples > 100


def test_arms_alternate_and_hold(small_plan):
    _, _, _, plan = small_plan
    arms = [s.arm for s in plan.steps]
    assert len(arms) == 3 and arms[0] != arms[1] != arms[2]
    # Each arm holds its part until the other has placed the next one.
    for prev, step in zip(plan.steps[:-1], plan.steps[1:], strict=True):
        assert step.hold_arm == prev.arm
    kinds = {(e.arm, e.kind) for e in plan.events}
    assert {("A", "hold"), ("B", "hold"), (arms[0], "ungrip")} <= kinds


def test_same_seed_gives_the_same_plan(small_plan):
    assembly, dp, config, plan = small_plan
    again = plan_two_arm_assembly(assembly, dp, config=config)
    assert len(again.steps) == len(plan.steps)
    for arm in ("A", "B"):
        for a, b in zip(plan.segments(arm), again.segments(arm), strict=True):
            assert a.kind == b.kind
            np.testing.assert_array_equal(a.q, b.q)
            np.testing.assert_array_equal(a.times, b.times)
    assert [(e.time_s, e.arm, e.kind, e.part) for e in plan.events] == [
        (e.time_s, e.arm, e.kind, e.part) for e in again.events
    ]


def test_plan_round_trips_through_json(small_plan):
    assembly, dp, _, plan = small_plan
    back = plan_from_dict(json.loads(json.dumps(plan_to_dict(plan))))
    assert [(s.part, s.arm, s.hold_arm) for s in back.steps] == [
        (s.part, s.arm, s.hold_arm) for s in plan.steps
    ]
    for arm in ("A", "B"):
        for a, b in zip(plan.segments(arm), back.segments(arm), strict=True):
            np.testing.assert_allclose(a.q, b.q)
            np.testing.assert_allclose(a.times, b.times)
    assert plan_to_dict(back) == plan_to_dict(plan)


def test_checker_reports_a_part_released_away_from_home(small_plan):
    from dataclasses import replace

    assembly, dp, _, plan = small_plan
    # Claim the last part was staged elsewhere: the pick no longer matches.
    last = plan.steps[-1]
    moved = last.T_world_staged.copy()
    moved[0, 3] += 0.05
    steps = (*plan.steps[:-1], replace(last, T_world_staged=moved))
    result = _check(replace(plan, steps=steps), assembly, plan.disassembly)
    assert not result.ok
    assert any("away from its staged pose" in p for p in result.problems)


def test_no_grasp_in_any_order_goes_back_to_the_sequence_planner(tmp_path):
    # A rod too thin for the cup on any face, beside a plate: refused at once, as no
    # order gives it a grasp. Without that early check every order fails for the
    # arms, and the planner asks for other orders until there are none.
    folder = write_stl_folder(
        tmp_path / "rod",
        {
            "plate": ((0.20, 0.20, 0.02), (0.0, 0.0, 0.01)),
            "rod": ((0.02, 0.20, 0.02), (0.11, 0.0, 0.01)),
        },
    )
    assembly = load_assembly(folder, units="m")
    cups = PlanConfig().with_tools({"A": "suction", "B": "suction"})
    dp = plan_disassembly(assembly, cups)
    with pytest.raises(NoPlanPossible) as err:
        plan_two_arm_assembly(assembly, dp, config=cups)
    assert "no tool grasps part 'rod' even with nothing else placed" in err.value.reason
    # Without it, the orchestrator tries every order.
    request = ArmRequest(assembly, None, cups, workcell_for(cups))
    failed = plan_orders(request, dp, Termination.within(60.0))
    assert isinstance(failed, Failure) and failed.status is Status.IMPOSSIBLE
    reason = failed.summary
    assert "part 'rod'" in reason and "order 2:" in reason
    assert "no other assembly order" in reason


def test_a_failed_order_is_replaced_by_another_from_the_sequence_planner(tmp_path):
    # A tile between two blocks on a plate, taller than them: removed first, so the
    # first order places it last, when both its faces are covered and the cup fits
    # nowhere (the band above the blocks is too narrow). The planner must ask for
    # an order that places it earlier.
    folder = write_stl_folder(
        tmp_path / "sandwich",
        {
            "plate": ((0.12, 0.26, 0.02), (0.0, 0.0, 0.01)),
            "block_x": ((0.10, 0.10, 0.10), (0.0, 0.06, 0.07)),
            "tile": ((0.10, 0.02, 0.13), (0.0, 0.0, 0.085)),
            "block_z": ((0.10, 0.10, 0.10), (0.0, -0.06, 0.07)),
        },
    )
    assembly = load_assembly(folder, units="m")
    config = PlanConfig(seed=1)
    dp = plan_disassembly(assembly, config)
    assert dp.assembly_order[-1] == "tile"
    plan = plan_two_arm_assembly(assembly, dp, config=config)
    order = plan.disassembly.assembly_order
    assert plan.stats["orders_failed"] >= 1
    assert order.index("tile") < len(order) - 1
    result = _check(plan, assembly, plan.disassembly)
    assert result.ok, result.problems


def test_reach_report_refuses_a_part_that_can_wait_nowhere_within_reach(tmp_path):
    from furniplan.grasps import grasp_candidates
    from furniplan.two_arm import check_grasp_reach

    folder = write_stl_folder(tmp_path / "plate", _PLATE_AND_BLOCKS)
    assembly = load_assembly(folder, units="m")
    dp = plan_disassembly(assembly, PlanConfig())
    grasps = [c.grasp for c in grasp_candidates(assembly.part("block_a"), assembly)]
    workcell = default_workcell()
    by_arm = {arm: grasps for arm in workcell.arm_names}
    check_grasp_reach("block_a", by_arm, dp, workcell, lambda arm, g: None)
    with pytest.raises(
        NoPlanPossible, match="'block_a' cannot be staged within reach.*pose, too high"
    ) as proven:
        check_grasp_reach("block_a", by_arm, dp, workcell, lambda arm, g: "too high")
    assert proven.value.part == "block_a"
    # Parallel-jaw grasps are a finite sample: that none of them stages is not a proof.
    from dataclasses import replace

    from furniplan.errors import BudgetExhausted

    jaws = {arm: [replace(g, face_index=-1) for g in gs] for arm, gs in by_arm.items()}
    with pytest.raises(BudgetExhausted) as sampled:
        check_grasp_reach("block_a", jaws, dp, workcell, lambda arm, g: "too high")
    assert sampled.value.part == "block_a" and sampled.value.phase == "planning both arms"


def test_a_long_run_of_failed_orders_is_summarised(monkeypatch):
    from furniplan.two_arm import orchestrator

    assembly = load_assembly(EXAMPLES / "box", units="mm")
    dp = plan_disassembly(assembly, PlanConfig())
    orders = iter([dp] * 4)

    def next_order(*args, **kwargs):
        found = next(orders, None)
        if found is None:
            raise NoPlanPossible("none left")
        return found

    monkeypatch.setattr(
        orchestrator, "plan_attempts", lambda *a: refusal("step 2 failed", False, 1)
    )
    monkeypatch.setattr(orchestrator, "plan_disassembly", next_order)
    request = ArmRequest(assembly, None, PlanConfig(), workcell_for(PlanConfig()))
    failed = plan_orders(request, dp, Termination.within(60.0))
    assert isinstance(failed, Failure)
    assert "order 3:" in failed.summary and "order 4:" not in failed.summary
    assert "and 2 more orders failed; no other assembly order" in failed.summary


def test_a_part_held_only_near_the_floor_is_refused_whatever_the_order(tmp_path):
    # A kick plate 46 mm high standing at a board's edge: its top edge is too narrow
    # for the cup and on its tall faces the cup sits 23 mm above the floor, where no
    # wrist fits. That holds at its final pose in every order, so no other order
    # is asked for and the reason says so, with the height.
    folder = write_stl_folder(
        tmp_path / "kick",
        {
            "board": ((0.40, 0.20, 0.018), (0.0, 0.0, 0.009)),
            "kick": ((0.40, 0.007, 0.046), (0.0, 0.1035, 0.023)),
        },
    )
    assembly = load_assembly(folder, units="m")
    cups = PlanConfig().with_tools({"A": "suction", "B": "suction"})
    with pytest.raises(NoPlanPossible) as err:
        plan_two_arm_assembly(assembly, plan_disassembly(assembly, cups), config=cups)
    reason = err.value.reason
    assert "grasps of part 'kick' works for either arm" in reason, reason
    assert "put the arm into the floor at its final pose (the TCP at most 23 mm above it)" in reason
    assert reason.endswith("no assembly order can change that")
    assert "order 1" not in reason


def test_a_smaller_cup_grips_a_rod_the_default_cup_cannot(tmp_path):
    # A 24 mm rod on a plate: the 30 mm cup needs a 36 mm disc, a 15 mm cup a 21 mm one.
    folder = write_stl_folder(
        tmp_path / "rod",
        {
            "plate": ((0.20, 0.20, 0.02), (0.0, 0.0, 0.01)),
            "rod": ((0.024, 0.16, 0.024), (0.0, 0.0, 0.032)),
        },
    )
    assembly = load_assembly(folder, units="m")
    cups = PlanConfig().with_tools({"A": "suction", "B": "suction"})
    dp = plan_disassembly(assembly, cups)
    with pytest.raises(NoPlanPossible, match=r"too narrow.*--cup MM") as err:
        plan_two_arm_assembly(assembly, dp, config=cups)
    assert err.value.part == "rod"
    small = replace(cups, cup_diameter_m=0.015)
    plan = plan_two_arm_assembly(assembly, dp, config=small)
    assert plan.cup_diameter_m == 0.015
    back = plan_from_dict(json.loads(json.dumps(plan_to_dict(plan))))
    assert back.cup_diameter_m == 0.015 and back.tool_length_m == plan.tool_length_m
    result = check_two_arm_plan(
        plan, assembly, tool_length_m=plan.tool_length_m, cup_diameter_m=plan.cup_diameter_m
    )
    assert result.ok, result.problems
    from furniplan.sim import validate_plan

    report = validate_plan(plan, assembly)
    assert report.ok, report


def test_a_search_cut_by_its_sampling_budget_is_not_reported_as_a_proof():
    # Joint-space searches with a budget of one check find no path wherever the
    # straight joint line is blocked: the box's placements fail for that, which is
    # no proof that no plan exists (exit 3, not "No Plan Possible").
    assembly = load_assembly(EXAMPLES / "box", units="mm")
    config = PlanConfig(rrt_time_s=1e-4)
    dp = plan_disassembly(assembly, config)
    request = ArmRequest(assembly, None, config, workcell_for(config))
    failed = plan_attempts(request, dp, Termination.within(300.0))
    assert isinstance(failed, Failure) and failed.status is Status.BUDGET
    err = error_of(failed)
    assert isinstance(err, BudgetExhausted) and not isinstance(err, NoPlanPossible)
    assert "not proven impossible" in str(err) and "sampling budget" in str(err)


def test_the_checker_applies_the_plan_s_recorded_turn_itself():
    """A plan of the box turned a quarter about z, its record saying so, checks against
    the box as loaded; the same plan recorded as not turned does not."""
    from dataclasses import replace

    from furniplan.geometry import make_pose

    loaded = load_assembly(EXAMPLES / "box", units="mm")
    turn = make_pose(np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]))
    turned = loaded.transformed(turn)
    dp = plan_disassembly(turned, PlanConfig(orientation="as-is"))
    plan = plan_two_arm_assembly(turned, dp, config=PlanConfig(orientation="as-is"))
    # The turn and the shift back onto the floor's centre: from any one part's centroid.
    name = dp.assembly_order[0]
    T_world_assembly = turn.copy()
    T_world_assembly[:3, 3] = turned.part(name).centroid - turn[:3, :3] @ loaded.part(name).centroid
    recorded = replace(plan, disassembly=replace(dp, T_world_assembly=T_world_assembly))
    assert _check(recorded, loaded, dp).ok, _check(recorded, loaded, dp).problems
    assert not _check(plan, loaded, dp).ok
