"""The holding arm and the next arm's way in (two_arm/next_arm.py), on the table's
real meshes: the next arm's ways are its configurations all along the next part's
finishing path, and the first placement holds where one of them stays free."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from furniplan.blueprint import load_assembly
from furniplan.config import PlanConfig
from furniplan.geometry import analyse_contacts
from furniplan.sequence import plan_disassembly
from furniplan.two_arm import (
    ArmMotion,
    ArmState,
    GraspChoice,
    Layout,
    PlacementResult,
    PlanCaches,
    Problem,
    StepInput,
    blocked_by,
    grasp_paths,
    in_the_way,
    next_arm_paths,
    place_part,
    room,
    stage_for,
    workcell_for,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def table():
    assembly = load_assembly(EXAMPLES / "table", units="mm")
    config = PlanConfig()
    plan = plan_disassembly(assembly, config)
    contacts = analyse_contacts(assembly, config.tolerances)
    motion = ArmMotion(Problem.build(assembly, contacts, plan, workcell_for(config), config))
    return motion, PlanCaches(), GraspChoice(motion)


def test_next_arm_paths_follow_the_finishing_path_free_of_floor_self_and_parts(table):
    motion, caches, grasps = table
    problem = motion.problem
    first, second = problem.order[:2]
    nxt = next_arm_paths(motion, caches, second, "B", grasps.usable(second, "B"))
    assert nxt.paths and 0 < nxt.n_chosen <= len(nxt.paths)
    home = problem.sequence.finishing_path(second)
    scene = motion.scene("B", Layout(None, {first: problem.final_pose(first)}), "test")
    for p in nxt.paths:
        tcp = problem.kin["B"].tcp(p.q)
        np.testing.assert_allclose(tcp[0], home[0] @ p.grasp.T_part_tcp, atol=1e-6)
        np.testing.assert_allclose(tcp[-1], home[-1] @ p.grasp.T_part_tcp, atol=1e-6)
        assert scene.first_invalid(p.q) < 0


def test_first_placement_holds_clear_of_the_next_arms_way_in(table):
    motion, caches, grasps = table
    problem = motion.problem
    order = problem.order
    first, second = order[:2]
    nxt = next_arm_paths(motion, caches, second, "B", grasps.usable(second, "B"))
    # Some ways of holding the first part at home block the next arm's best grasp
    # although the next arm's final configurations of other grasps stay free.
    T = problem.final_pose(first)
    coll = motion.arms["A"]
    verdicts = []
    for g in grasps.usable(first, "A"):
        for sol in problem.kin["A"].ik(T @ g.T_part_tcp):
            if coll.hits_floor(sol.q) or coll.self_collides(sol.q):
                continue
            left = room(motion, "A", sol.q, nxt)
            others = motion.arms["B"]
            ends_free = sum(not coll.hits_arm(sol.q, others, p.q[-1]) for p in nxt.paths)
            assert left[1] <= ends_free  # all along is stricter than at the end
            verdicts.append((in_the_way(left, nxt), ends_free > 0))
            # A grasp is passed over only when the holding arm surely blocks it.
            best = grasps.usable(second, "B")[0]
            sure = grasp_paths(motion, caches, second, "B", best)[1] == 0
            blocked = blocked_by(motion, caches, ("A", sol.q), second, "B", best)
            assert blocked == (sure and left[0] == 0)
    assert (True, True) in verdicts and (False, True) in verdicts
    # The placement picks an insert branch that leaves the next arm a way.
    arms = {n: "AB"[k % 2] for k, n in enumerate(order)}
    chosen = {n: grasps.usable(n, arms[n])[0] for n in order}
    staged = stage_for(motion, caches, arms, chosen)
    wc = problem.workcell
    states = {a: ArmState(wc.home(a)) for a in wc.arm_names}
    step = StepInput(0, first, "A", chosen[first], staged[first], states, {}, staged, 0.0,
                     next_part=second, next_arm=nxt)  # fmt: skip
    res = place_part(motion, caches, step)
    assert isinstance(res, PlacementResult)
    assert not in_the_way(room(motion, "A", res.states["A"].q, nxt), nxt)
