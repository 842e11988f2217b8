"""Two-arm planning: timing, joint motions, Cartesian following, the reach report,
and end-to-end plans checked by the independent checker (slow)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from furniplan.assembly.cartesian import follow, line_poses
from furniplan.assembly.motion import plan_joint_path
from furniplan.assembly.planner import plan_two_arm_assembly
from furniplan.assembly.timing import time_path
from furniplan.blueprint import load_assembly
from furniplan.config import PlanConfig
from furniplan.errors import NoPlanPossible
from furniplan.models import write_model
from furniplan.robot.workcell import default_workcell
from furniplan.sequence.planner import plan_disassembly

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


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


def test_joint_path_avoids_a_blocked_region_and_is_repeatable():
    # Joint 1 may not pass through [0.4, 0.6] unless joint 2 is above 0.5.
    def valid(q):
        return not (0.4 <= q[0] <= 0.6 and q[1] < 0.5)

    lo, hi = np.full(6, -np.pi), np.full(6, np.pi)
    a, b = np.zeros(6), np.r_[1.0, np.zeros(5)]
    runs = [plan_joint_path(valid, a, b, lo, hi, resolution_rad=0.01, time_s=2.0, seed=7)
            for _ in range(2)]  # fmt: skip
    assert runs[0].found and runs[0].rrt
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    path = runs[0].q
    for qa, qb in zip(path[:-1], path[1:], strict=True):
        for u in np.linspace(0, 1, 200):
            assert valid(qa + u * (qb - qa))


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


@pytest.mark.slow
@pytest.mark.parametrize("name", ["box", "table", "bookshelf"])
def test_examples_plan_and_pass_the_checker(name):
    from tests.checkers.two_arm import check_two_arm_plan

    assembly = load_assembly(EXAMPLES / name, units="mm")
    config = PlanConfig(orientation="auto")
    dp = plan_disassembly(assembly, config)
    plan = plan_two_arm_assembly(assembly, dp, config=config)
    assert [s.arm for s in plan.steps][:2] == ["A", "B"]
    result = check_two_arm_plan(plan, assembly)
    assert result.ok, result.problems
