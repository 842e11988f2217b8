"""The holding arm and the next arm's way in (assembly/next_arm.py), on the table's
real meshes: the next arm's ways are its configurations all along the next part's
finishing path, and the first placement holds where one of them stays free."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from furniplan.assembly.arm_staging import stage_for
from furniplan.assembly.context import ArmState, PlanContext
from furniplan.assembly.grasp_choice import GraspChoice
from furniplan.assembly.graspable import workcell_for
from furniplan.assembly.next_arm import _grasp_paths, blocked_by, in_the_way, next_arm_paths, room
from furniplan.assembly.placement import place_part
from furniplan.blueprint import load_assembly
from furniplan.config import PlanConfig
from furniplan.geometry.contacts import analyse_contacts
from furniplan.sequence.planner import plan_disassembly

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module")
def table():
    assembly = load_assembly(EXAMPLES / "table", units="mm")
    config = PlanConfig()
    plan = plan_disassembly(assembly, config)
    ctx = PlanContext(assembly, plan, workcell_for(config), config,
                      analyse_contacts(assembly, config.tolerances))  # fmt: skip
    return ctx, GraspChoice(ctx, ctx.contacts)


def test_next_arm_paths_follow_the_finishing_path_free_of_floor_self_and_parts(table):
    ctx, grasps = table
    first, second = ctx.plan.assembly_order[:2]
    nxt = next_arm_paths(ctx, second, "B", grasps.usable(second, "B"))
    assert nxt.paths and 0 < nxt.n_chosen <= len(nxt.paths)
    home = ctx.plan.finishing_path(second)
    scene = ctx.scene("B", None, {first: ctx.plan.finishing_path(first)[-1]}, phase="test")
    for p in nxt.paths:
        tcp = ctx.kin["B"].tcp(p.q)
        np.testing.assert_allclose(tcp[0], home[0] @ p.grasp.T_part_tcp, atol=1e-6)
        np.testing.assert_allclose(tcp[-1], home[-1] @ p.grasp.T_part_tcp, atol=1e-6)
        assert scene.first_invalid(p.q) < 0


def test_first_placement_holds_clear_of_the_next_arms_way_in(table):
    ctx, grasps = table
    order = ctx.plan.assembly_order
    first, second = order[:2]
    nxt = next_arm_paths(ctx, second, "B", grasps.usable(second, "B"))
    # Some ways of holding the first part at home block the next arm's best grasp
    # although the next arm's final configurations of other grasps stay free.
    T = ctx.plan.finishing_path(first)[-1]
    coll = ctx.arms["A"]
    verdicts = []
    for g in grasps.usable(first, "A"):
        for sol in ctx.kin["A"].ik(T @ g.T_part_tcp):
            if coll.hits_floor(sol.q) or coll.self_collides(sol.q):
                continue
            left = room(ctx, "A", sol.q, nxt)
            ends_free = sum(not coll.hits_arm(sol.q, ctx.arms["B"], p.q[-1]) for p in nxt.paths)
            assert left[1] <= ends_free  # all along is stricter than at the end
            verdicts.append((in_the_way(left, nxt), ends_free > 0))
            # A grasp is passed over only when the holding arm surely blocks it.
            best = grasps.usable(second, "B")[0]
            sure = _grasp_paths(ctx, second, "B", best)[1] == 0
            assert blocked_by(ctx, "A", sol.q, second, "B", best) == (sure and left[0] == 0)
    assert (True, True) in verdicts and (False, True) in verdicts
    # The placement picks an insert branch that leaves the next arm a way.
    arms = {n: "AB"[k % 2] for k, n in enumerate(order)}
    chosen = {n: grasps.usable(n, arms[n])[0] for n in order}
    staged = stage_for(ctx, arms, chosen)
    states = {a: ArmState(ctx.workcell.home(a)) for a in ctx.workcell.arm_names}
    res = place_part(ctx, 0, first, "A", chosen[first], staged[first], states, {}, staged, 0.0,
                     last=False, next_part=second, next_arm=nxt)  # fmt: skip
    assert not in_the_way(room(ctx, "A", res.states["A"].q, nxt), nxt)
